"""Airtime of a typical BSM and of superframes of 0..50 objects under a scenario's radio settings."""

import numpy as np

from desim.config import PerceptionSection, RadioSection
from desim.messages import (
    PSID_BSM,
    PSID_SUPERFRAME,
    GeoReference,
    ObjectType,
    Superframe,
    bsm_fields,
    encode_bsm,
    encode_superframe,
    frame_bytes,
    temporary_id,
)
from radio_models.phy80211p import airtime_s

SUPERFRAME_OBJECTS = (0, 1, 5, 10, 20, 50)
LIDAR_RANGE_M = PerceptionSection.model_fields["max_range_m"].default
"""Objects of the typical superframes lie within the default LIDAR range (thesis 4.1: 120 m)."""


def _typical_bsm_payload(geo: GeoReference) -> bytes:
    """BSMcoreData of a passenger car 120 m east of the origin at 50 km/h (values are illustrative)."""
    fields = bsm_fields(
        ids=["veh_0"],
        x_m=np.array([120.0]),
        y_m=np.array([-40.0]),
        heading_rad=np.array([0.3]),  # counter-clockwise from east
        speed_mps=np.array([13.9]),  # 50 km/h
        accel_mps2=np.array([0.4]),
        length_m=np.array([4.6]),
        width_m=np.array([1.8]),
        t_s=12.3,
        msg_count=5,
        geo=geo,
    )
    return encode_bsm(fields, 0)


def _typical_superframe(n_objects: int, seed: int = 0) -> Superframe:
    """An AV's object list: n vehicles within the default LIDAR range (PerceptionSection.max_range_m)."""
    g = np.random.default_rng(seed)
    ref = np.array([812.3, -95.7])
    radius = LIDAR_RANGE_M * np.sqrt(g.uniform(0.0, 1.0, n_objects))
    angle = g.uniform(0.0, 2.0 * np.pi, n_objects)
    heading = g.choice([0.0, np.pi / 2, np.pi, -np.pi / 2], n_objects) + g.normal(0.0, 0.05, n_objects)
    speed = g.uniform(0.0, 30.0, n_objects)
    cov = np.zeros((n_objects, 2, 2))
    cov[:, 0, 0], cov[:, 1, 1] = g.uniform(0.05, 0.4, n_objects), g.uniform(0.05, 0.4, n_objects)
    cov[:, 0, 1] = cov[:, 1, 0] = 0.3 * np.sqrt(cov[:, 0, 0] * cov[:, 1, 1]) * g.uniform(-1.0, 1.0, n_objects)
    vel_cov = np.zeros((n_objects, 2, 2))
    vel_cov[:, 0, 0] = vel_cov[:, 1, 1] = g.uniform(0.05, 1.0, n_objects)
    return Superframe(
        sender_id=temporary_id("av_0"),
        t_s=12.3,
        ref_x_m=float(ref[0]),
        ref_y_m=float(ref[1]),
        ref_heading_rad=0.3,
        object_ids=g.integers(0, 65536, n_objects),
        xy_m=ref + np.column_stack((radius * np.cos(angle), radius * np.sin(angle))),
        vel_mps=np.column_stack((speed * np.cos(heading), speed * np.sin(heading))),
        cov_m2=cov,
        vel_cov_m2ps2=vel_cov,
        pos_vel_cov_m2ps=0.5 * np.sqrt(np.abs(cov * vel_cov)),  # correlated like a tracker's; sizes do not
        # depend on the values (UPER sends each constrained INTEGER in its fixed width)
        age_s=g.uniform(0.0, 0.3, n_objects),
        obj_type=np.full(n_objects, int(ObjectType.VEHICLE)),
        msg_count=7,
    )


def _airtime_row(cls, channel, objects, payload_bytes, radio: RadioSection, psid: int) -> dict:
    cfg = radio.cch if channel == "cch" else radio.sch
    mpdu = frame_bytes(
        payload_bytes, security=radio.security, certificate_bytes=radio.certificate_bytes, psid=psid
    )
    return {
        "cls": cls,
        "channel": channel,
        "objects": objects,
        "payload_bytes": int(payload_bytes),
        "mpdu_bytes": int(mpdu),
        "rate_mbps": float(cfg.rate_mbps),
        "airtime_us": float(np.round(airtime_s(mpdu, cfg.rate_mbps) * 1e6, 6)),
    }


def airtimes(radio: RadioSection, geo: GeoReference | None = None) -> list[dict]:
    """Airtime of a BSM (CCH rate) and of superframes with 0..50 objects (SCH rate), with the configured
    IEEE 1609.2 security; rows {cls, channel, objects (None for the BSM), payload_bytes, mpdu_bytes,
    rate_mbps, airtime_us}."""
    geo = geo or GeoReference()
    rows = [_airtime_row("bsm", "cch", None, len(_typical_bsm_payload(geo)), radio, PSID_BSM)]
    for k in SUPERFRAME_OBJECTS:
        payload = encode_superframe(_typical_superframe(k), geo)
        rows.append(_airtime_row("superframe", "sch", k, len(payload), radio, PSID_SUPERFRAME))
    return rows
