"""The cellular/cloud path: uplink -> cloud -> (cloud-to-cloud) -> downlink, each hop a latency model.

A message goes up once (uplink latency + serialization of its bytes at uplink_bps), is
processed by the cloud, optionally crosses to a second cloud, and comes down to every
intended receiver separately (downlink latency + serialization at downlink_bps). Each of
uplink and downlink loses the message independently with loss_probability. A sender inside
a coverage hole reaches nobody (outcome dead_zone). desim.net.cellular_path sends on it.
"""

from dataclasses import dataclass

import numpy as np
from scipy.special import gammaincinv

from desim.config import CellularSection, ModelSpec
from desim.net.frames import CELLULAR_LOSS, DEAD_ZONE, DELIVERED

INTERACTIONS = 5000
"""Table 5 of the thesis reports maxima over 5,000 interactions (6.3)."""
TABLE5_MAX_S = {"rsu_obu": 0.100, "host": 0.010, "uplink": 0.300, "cloud_to_cloud": 0.100, "downlink": 0.250}
"""Thesis Table 5 maxima: DSRC RSU-OBU 100 ms, OBU-ROS 10 ms, ROS-cloud 300 ms, cloud-cloud 100 ms,
cloud-ROS 250 ms."""


def table5_model(hop: str) -> ModelSpec:
    """Reconstructed hop model whose maximum over 5,000 draws is about the Table 5 value.

    The thesis gives maxima only. Reconstruction: a shifted gamma (shape 9) with shift 20 % of
    the maximum and its (1 - 1/5000) quantile at the maximum; the spread of the sample maximum
    is then about 5 % of it.
    """
    max_s = TABLE5_MAX_S[hop]
    shape = 9.0
    scale_s = 0.8 * max_s / gammaincinv(shape, 1.0 - 1.0 / INTERACTIONS)  # unit Gamma's quantile
    return ModelSpec(type="shifted_gamma", shift_s=0.2 * max_s, shape=shape, scale_s=scale_s)


def hop_models(cfg: CellularSection) -> dict[str, object]:
    """Latency model per hop: the configured one, else the preset's, else zero latency."""
    preset = {
        "uplink": "uplink",
        "cloud": None,
        "cloud_to_cloud": "cloud_to_cloud",
        "downlink": "downlink",
        "host": "host",
    }
    models = {}
    for hop, table5_hop in preset.items():
        spec = getattr(cfg, hop)
        if spec is None:
            if cfg.preset == "thesis_table5" and table5_hop is not None:
                spec = table5_model(table5_hop)
            else:
                spec = ModelSpec(type="constant", latency_s=0.0)
        models[hop] = spec.build()
    return models


@dataclass(frozen=True, slots=True)
class CellularFates:
    """What the cellular path did to one message: per receiver its outcome and arrival, and the hops."""

    outcome: np.ndarray
    """(n,) int8: delivered, cellular_loss (up- or downlink) or dead_zone (the sender is in a hole)."""
    arrival_s: np.ndarray
    """(n,) arrival at each receiver's OBU."""
    hops: dict[str, float]
    """uplink, cloud, cloud_to_cloud latencies (s), and downlink of the first receiver."""
    downlink_s: np.ndarray
    """(n,) downlink latency per receiver."""


class CellularHops:
    """The hop latency models and loss of the cellular/cloud path, drawn per message."""

    def __init__(self, cfg: CellularSection, rng: np.random.Generator):
        self.cfg, self.rng = cfg, rng
        self.models = hop_models(cfg)

    def draw(
        self, now_s: float, n_bytes: int, n_receivers: int, *, sender_in_hole: bool, uplink=None
    ) -> CellularFates:
        """The fates of one message sent at now_s to n receivers; `uplink` replaces the uplink latency
        model (an RSU's wired backhaul)."""
        n = n_receivers
        up_s = (
            float((uplink or self.models["uplink"]).sample_s(1, self.rng)[0])
            + 8 * n_bytes / self.cfg.uplink_bps
        )
        cloud_s = float(self.models["cloud"].sample_s(1, self.rng)[0])
        c2c_s = float(self.models["cloud_to_cloud"].sample_s(1, self.rng)[0]) if self.cfg.two_clouds else 0.0
        down_s = self.models["downlink"].sample_s(n, self.rng) + 8 * n_bytes / self.cfg.downlink_bps
        lost_up = self.rng.random() < self.cfg.loss_probability
        lost_down = self.rng.random(n) < self.cfg.loss_probability
        arrival_s = now_s + up_s + cloud_s + c2c_s + down_s
        outcome = np.full(n, DELIVERED, dtype=np.int8)
        outcome[lost_down] = CELLULAR_LOSS
        if lost_up:
            outcome[:] = CELLULAR_LOSS
        if sender_in_hole:
            outcome[:] = DEAD_ZONE
        hops = {"uplink": up_s, "cloud": cloud_s, "cloud_to_cloud": c2c_s, "downlink": down_s}
        return CellularFates(outcome, arrival_s, hops, down_s)
