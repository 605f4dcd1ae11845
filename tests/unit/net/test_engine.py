"""The channel engine (desim.net.engine: EDCA, frames and their ends in compiled code, its events in its own
heap) gives what EdcaMac and the medium's Python path give, frame for frame and draw for draw: busy
contended channels with every access category, full queues, a device leaving with frames queued, both
contentions, error-rate decoding with and without capture, Rayleigh and Nakagami fading, and events of
the kernel's own at the same instants and priorities (SimPy events interleave by their shared ids)."""

import numpy as np
import pytest

from desim.config import ModelSpec
from desim.kernel.env import Priority
from desim.net import engine_core
from desim.net.engine import ChannelEngine
from desim.net.frames import OUTCOMES
from tests.unit.net.harness import Harness, channel_cfg

ACS = ("AC_VO", "AC_VI", "AC_BE", "AC_BK")


def _journaled(h: Harness) -> list:
    """The engines' quiet frames as `_run` lists ended ones, both journals taken whenever one is full and
    at the end, merged by their numbers in end order."""
    taken = []

    def take():
        for mac in h.macs.values():
            j = mac.journal()
            if j is not None:
                rows = np.cumsum(j.n_candidates) - j.n_candidates
                for k, (frame, n, seq) in enumerate(zip(j.frames, j.n_candidates, j.seq, strict=True)):
                    c = slice(rows[k], rows[k] + n)
                    t_start_s, t_end_s = j.times_s[k].tolist()
                    ended = (frame.device, j.channel, t_start_s, t_end_s, j.candidates[c], j.outcome[c])
                    taken.append((seq, (*ended, j.links[2, c], j.links[1, c])))

    for mac in h.macs.values():
        mac.defer(lambda cls: True, take)
    return taken, take


def _run(engine: bool, contention: str, fading: str, capture_margin_db, seed: int, quiet: bool = False):
    """60 devices on 300 m x 300 m; 2,500 frames enqueued over 0.25 s, twice what the channels carry (random
    senders, categories, sizes, a fifth on the service channel; some at instants shared with kernel events
    that record the order they ran in); device 7 leaves at 0.15 s.
    Returns what ended (sender, start, end, candidates, outcomes, SINRs), the drops, the order of the
    kernel's marker events and the streams' next values."""
    g = np.random.default_rng(seed)
    reception = ModelSpec(type="ns3_table", detect_dbm=-95.0, capture_margin_db=capture_margin_db)
    cfg = channel_cfg(
        pathloss=ModelSpec(type="log_distance", exponent=2.7),
        fading=ModelSpec(type=fading),
        reception=reception,
    )
    sch = channel_cfg(172, pathloss=ModelSpec(type="free_space"), reception=reception)
    h = Harness(g.uniform(0.0, 300.0, (60, 2)), cch=cfg, sch=sch, mac=contention, engine=engine)
    assert all(isinstance(mac, ChannelEngine) == engine for mac in h.macs.values())
    if quiet:  # every frame ends into the journals
        journaled, take = _journaled(h)
    order = []
    times = np.round(np.sort(g.uniform(0.0, 0.25, 2500)), 5)  # 10 us grid: many shared instants
    for i, t_s in enumerate(times):
        sender, ac, size = int(g.integers(0, 60)), ACS[int(g.integers(0, 4))], int(g.integers(100, 1200))
        kind = "sch" if i % 5 == 0 else "cch"  # both channels' engines, their events interleaved

        def go(_e, sender=sender, ac=ac, size=size, kind=kind):
            if h.devices.present[sender]:  # as the senders do (desim.apps.radio_port, the BSM sender)
                h.macs[kind].enqueue(h.frame(sender, kind, ac=ac, mpdu_bytes=size))

        h.kernel.at(float(t_s), Priority.SEND).callbacks.append(go)
        if i % 7 == 0:  # a kernel event at the same instant, after the engine's SEND and DELIVER ones
            h.kernel.at(float(t_s), Priority.DELIVER).callbacks.append(lambda _e, i=i: order.append(i))
    for _ in range(4):  # d7 fills its queue just before it leaves at 0.15 s: frames queued when it leaves
        h.kernel.at(0.1499, Priority.SEND).callbacks.append(lambda _e: h.macs["cch"].enqueue(h.frame(7)))
    h.kernel.at(0.15).callbacks.append(lambda _e: h.devices.remove("d7", 0.15))
    h.kernel.run()
    if quiet:
        assert not h.ended
        take()
        return [ended for _, ended in sorted(journaled, key=lambda x: x[0])]
    ended = [
        (
            a.frame.device,
            a.channel,
            a.t_start_s,
            a.t_end_s,
            a.candidates,
            a.outcome,
            a.sinr_db,
            a.rx_power_dbm,
        )
        for a, _, _ in h.ended
    ]
    drops = [(d.message.msg_id, d.t_start_s) for d in h.drops]
    streams = tuple(x.rng.random() for x in (*h.channels.values(), *h.macs.values()))
    return ended, drops, order, streams


@pytest.mark.parametrize(
    "contention, fading, capture_margin_db",
    [("edca", "nakagami", None), ("dcf", "rayleigh", None), ("edca", "nakagami", 5.0)],
)
def test_the_engine_gives_what_the_python_path_gives(contention, fading, capture_margin_db, monkeypatch):
    cleared, slots_of = [], engine_core.cleared

    def counted(st):
        slots = slots_of(st)
        cleared.extend(slots.tolist())
        return slots

    monkeypatch.setattr(engine_core, "cleared", counted)
    expected = _run(False, contention, fading, capture_margin_db, seed=3)
    got = _run(True, contention, fading, capture_margin_db, seed=3)
    assert cleared  # the departed device's queued frames were dropped (their frame slots freed)
    (e_ended, e_drops, e_order, e_streams), (g_ended, g_drops, g_order, g_streams) = expected, got
    assert len(e_ended) > 1000 and len(e_drops) > 20  # a saturated channel with full queues
    assert len(g_ended) == len(e_ended)
    for x, y in zip(g_ended, e_ended, strict=True):  # in the order they ended, across both channels
        assert x[:4] == y[:4]
        for a, b in zip(x[4:], y[4:], strict=True):
            assert np.array_equal(a, b)
    assert g_drops == e_drops and g_order == e_order and g_streams == e_streams
    assert {x[1] for x in e_ended} == {178, 172}
    outcomes = {OUTCOMES[o] for x in e_ended for o in x[5]}
    assert {"delivered", "collision", "receiver_busy", "half_duplex"} <= outcomes


def test_quiet_frames_end_in_the_journal_with_what_they_would_pass_on():
    """Frames no part receives end in the engines' journals (desim.net.engine.ChannelEngine.defer): the
    same frames, in the same order across both channels' engines, with the same candidates, outcomes,
    SINRs and powers as the Aired records they would have been."""
    expected, _, _, _ = _run(True, "edca", "nakagami", None, seed=5)
    got = _run(True, "edca", "nakagami", None, seed=5, quiet=True)
    assert len(got) == len(expected) > 1000
    for x, y in zip(got, expected, strict=True):
        assert x[:4] == y[:4]
        for a, b in zip(x[4:], y[4:], strict=True):
            assert np.array_equal(a, b)
