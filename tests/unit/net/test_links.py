"""A frame's links evaluated in compiled passes (Medium._compiled_links) are those of the array code
(Medium._array_links), value for value and draw for draw, for every model with a compiled form, on moving,
accelerating and braking devices at instants across a World step, senders with and without a radio for
the channel, and with candidates from the spatial index."""

import numpy as np
import pytest

import desim.net.medium as medium_module
from desim.config import ModelSpec
from desim.kernel import Kernel
from desim.net.medium import Channel, Medium
from radio_models.contract import agree
from tests.unit.net.harness import channel_cfg, moving_devices

MODELS = [
    ("two_ray_interference", {}, "lognormal", "nakagami", {}),
    ("log_distance", {"exponent": 2.5, "reference_loss_db": 47.85}, "no_shadowing", "nakagami",
     {"breakpoint2_m": 200.0}),
    ("log_distance", {"breakpoint_m": 100.0, "reference_m": 2.0}, "lognormal", "rayleigh", {}),
    ("free_space", {}, "no_shadowing", "no_fading", {}),
    ("winner_b1", {}, "lognormal", "nakagami", {"m_near": 3.0, "m_far": 1.0}),
    ("tgpp_urban", {"los": False}, "lognormal", "rayleigh", {}),
    ("tgpp_highway_los", {}, "no_shadowing", "nakagami", {}),
]  # fmt: skip


def links(kind, cfg, devices, sender, t_s, compiled: bool):
    channel = Channel(kind, cfg, np.random.default_rng(11))
    medium = Medium(Kernel(1), devices, {kind: channel}, out=None)
    assert channel.link_models is not None
    links = medium._compiled_links if compiled else medium._array_links
    values = links(channel, medium.listening(channel), sender, t_s, 20.0)
    return *values, channel.rng.random()  # the stream after the frame's draws


@pytest.mark.parametrize("models", MODELS, ids=[f"{m[0]}-{m[2]}-{m[3]}" for m in MODELS])
@pytest.mark.parametrize("indexed", [False, True])
def test_compiled_links_equal_the_array_links(models, indexed, monkeypatch):
    pathloss, pathloss_params, shadowing, fading, fading_params = models
    if indexed:
        monkeypatch.setattr(medium_module, "INDEXED_LISTENERS", 50)
    rng = np.random.default_rng(7)
    # 3 km, braking hard enough that some stop within the step; a tenth without a service-channel radio
    devices = moving_devices(300, rng, road_m=3000.0, accel_mps2=(-60.0, 3.0), sch=lambda i: i % 10 != 3)
    for kind, number in (("cch", 178), ("sch", 172)):
        cfg = channel_cfg(
            number,
            pathloss=ModelSpec(type=pathloss, **pathloss_params),
            shadowing=ModelSpec(type=shadowing),
            fading=ModelSpec(type=fading, **fading_params),
        )
        for t_s in (0.0, 0.031, 0.0999):
            for sender in (*rng.integers(0, 300, 4), 3):  # device 3 has no service-channel radio
                a = links(kind, cfg, devices, int(sender), t_s, compiled=True)
                b = links(kind, cfg, devices, int(sender), t_s, compiled=False)
                assert len(a[0]) > 10
                for x, y in zip(a, b, strict=True):
                    assert agree(x, y)  # bit for bit but where numpy's math differs (radio_models.contract)
