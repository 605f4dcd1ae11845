"""Payload superframe (thesis §4.1): an AV's tracked obstacles as Gaussians, UPER-encoded, and its
low-resolution copy (thesis §6.1.3). A project-defined object list in the spirit of SAE J3224 SDSM."""

from dataclasses import dataclass, replace
from enum import IntEnum
from functools import cached_property

import numpy as np

from desim.geometry import inv2
from desim.messages import superframe_core, superframe_uper
from desim.messages.codec import DecodeError, decode
from desim.messages.geo import GeoReference
from desim.messages.units import (
    MSG_COUNT_MODULUS,
    heading_rad,
    heading_units,
    position_deg,
    position_units,
    quantise,
    sec_mark_ms,
    send_time_s,
)

MAX_OBJECTS = superframe_uper.MAX_OBJECTS  # superframe_subset.asn: SEQUENCE (SIZE(0..255)) OF DetectedObject
VAR_SATURATED_M2 = 655.35  # varX/varY 65535 x 0.01 m^2: read as "at least this uncertain"
_OBJECT_MEMBERS = tuple(name for name, _, _ in superframe_uper.OBJECT_LAYOUT)
_COLUMN = {name: i for i, name in enumerate(_OBJECT_MEMBERS)}
_PER_OBJECT = (
    "object_ids",
    "xy_m",
    "vel_mps",
    "cov_m2",
    "vel_cov_m2ps2",
    "pos_vel_cov_m2ps",
    "age_s",
    "obj_type",
)


class ObjectType(IntEnum):
    """superframe_subset.asn ObjectType."""

    UNKNOWN = 0
    VEHICLE = 1
    VRU = 2
    ANIMAL = 3


@dataclass(eq=False)
class Superframe:
    """One AV's object list at `t_s`: k objects as arrays in network metres (east, north) and seconds."""

    sender_id: int  # J2735 TemporaryID of the sender, as `temporary_id(vehicle_id)`
    t_s: float  # time of the estimates
    ref_x_m: float  # reference position: the sender's centre
    ref_y_m: float
    ref_heading_rad: float  # the sender's heading, counter-clockwise from east
    object_ids: np.ndarray  # (k,) track ids (sent modulo 65536)
    xy_m: np.ndarray  # (k, 2) mean positions at t_s
    vel_mps: np.ndarray  # (k, 2) velocities
    cov_m2: np.ndarray  # (k, 2, 2) position covariances
    vel_cov_m2ps2: np.ndarray  # (k, 2, 2) velocity covariances
    pos_vel_cov_m2ps: np.ndarray  # (k, 2, 2) E[(p - p^)(v - v^)^T]: rows position x, y, columns velocity
    age_s: np.ndarray  # (k,) time since each estimate's last measurement (the estimate is at t_s)
    obj_type: np.ndarray  # (k,) ObjectType codes
    msg_count: int = 0  # sent modulo 128

    def __post_init__(self):
        self.object_ids = np.asarray(self.object_ids, dtype=np.int64).reshape(-1)
        self.xy_m = np.asarray(self.xy_m, dtype=float).reshape(-1, 2)
        self.vel_mps = np.asarray(self.vel_mps, dtype=float).reshape(-1, 2)
        self.cov_m2 = np.asarray(self.cov_m2, dtype=float).reshape(-1, 2, 2)
        self.vel_cov_m2ps2 = np.asarray(self.vel_cov_m2ps2, dtype=float).reshape(-1, 2, 2)
        self.pos_vel_cov_m2ps = np.asarray(self.pos_vel_cov_m2ps, dtype=float).reshape(-1, 2, 2)
        self.age_s = np.asarray(self.age_s, dtype=float).reshape(-1)
        self.obj_type = np.asarray(self.obj_type, dtype=np.int8).reshape(-1)
        lengths = {name: len(getattr(self, name)) for name in _PER_OBJECT}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"per-object arrays differ in length: {lengths}")

    @cached_property
    def packed(self) -> np.ndarray:
        """(k, 17) the objects as one array for their receivers (desim.fusion.received_core's columns:
        position, velocity, the three covariances row-major, age), made once: every receiver of a
        transmission shares its decoded superframe, which is not changed after it is made."""
        k = len(self.xy_m)
        return np.concatenate(
            (
                self.xy_m,
                self.vel_mps,
                self.cov_m2.reshape(k, 4),
                self.vel_cov_m2ps2.reshape(k, 4),
                self.pos_vel_cov_m2ps.reshape(k, 4),
                self.age_s[:, None],
            ),
            axis=1,
        )


def encode_superframe(sf: Superframe, geo: GeoReference) -> bytes:
    """UPER Superframe; objects go as offsets from the reference position as receivers will decode it."""
    if len(sf.object_ids) > MAX_OBJECTS:
        raise ValueError(
            f"{len(sf.object_ids)} objects; a superframe holds at most {MAX_OBJECTS} (low_resolution)"
        )
    if not np.isfinite([sf.ref_x_m, sf.ref_y_m]).all():
        raise ValueError("a superframe needs a finite reference position")
    ref_lat, ref_lon = position_units(*geo.to_lat_lon(sf.ref_x_m, sf.ref_y_m))
    ref_xy_m = np.array(geo.to_xy(*position_deg(ref_lat, ref_lon)))
    pos_units = superframe_core.covariance_units(sf.cov_m2)
    gain_units, vel_units, ok = superframe_core.velocity_given_position_units(
        pos_units, sf.vel_cov_m2ps2, sf.pos_vel_cov_m2ps
    )
    if not ok:  # a singular position covariance: the pseudo-inverse, in numpy
        gain_units, vel_units = _velocity_given_position_units(
            pos_units, sf.vel_cov_m2ps2, sf.pos_vel_cov_m2ps
        )
    table = np.column_stack(
        [
            np.mod(sf.object_ids, 65536),
            sf.obj_type,
            quantise(sf.xy_m - ref_xy_m, 0.1, -32767, 32767, None),
            quantise(sf.vel_mps, 0.02, -8191, 8191, None),
            pos_units,
            quantise(sf.age_s, 0.001, 0, 65535, 65535),
            gain_units,
            vel_units,
        ]
    )
    if not 0 <= sf.sender_id < 2**32:
        raise ValueError(f"sender_id {sf.sender_id} is not a 4-octet TemporaryID (0..2^32-1)")
    header = {
        "id": sf.sender_id,
        "msgCnt": sf.msg_count % MSG_COUNT_MODULUS,
        "secMark": int(sec_mark_ms(sf.t_s)),
        "refLat": int(ref_lat),
        "refLong": int(ref_lon),
        "refHeading": int(heading_units(sf.ref_heading_rad)),
    }
    return superframe_uper.pack(header, table.astype(np.int64))


def decode_superframe(data: bytes, geo: GeoReference, now_s: float | None = None) -> Superframe:
    """A received Superframe in network metres; `t_s` as in `decode_bsm`. Malformed data -> DecodeError."""
    plain = superframe_uper.unpack(bytes(data)) if isinstance(data, bytes | bytearray | memoryview) else None
    if plain is None:  # anything but a plain in-range message: asn1tools reads it (or says why not)
        message = decode("Superframe", data)
        message["id"] = int.from_bytes(message["id"], "big")
        table = np.array(
            [[obj[name] for name in _OBJECT_MEMBERS] for obj in message["objects"]], dtype=np.int64
        ).reshape(-1, len(_OBJECT_MEMBERS))
    else:
        message, table = plain
    ref_lat_deg, ref_lon_deg = position_deg(message["refLat"], message["refLong"])
    if np.isnan(ref_lat_deg) or np.isnan(ref_lon_deg):
        raise DecodeError("malformed", "reference position unavailable")
    ref_x_m, ref_y_m = geo.to_xy(ref_lat_deg, ref_lon_deg)
    objects, failed = superframe_core.decoded(np.ascontiguousarray(table), float(ref_x_m), float(ref_y_m))
    if failed == superframe_core.POSITION_NOT_PSD:
        raise DecodeError("out_of_range", "covariance not positive semi-definite")
    if failed == superframe_core.VELOCITY_NOT_PSD:
        raise DecodeError("out_of_range", "velocity covariance not positive semi-definite")
    k = len(objects)
    sf = Superframe(
        sender_id=message["id"],
        t_s=float(send_time_s(message["secMark"], now_s)),
        ref_x_m=float(ref_x_m),
        ref_y_m=float(ref_y_m),
        ref_heading_rad=float(heading_rad(message["refHeading"])),
        object_ids=table[:, _COLUMN["objectId"]],
        xy_m=objects[:, 0:2],
        vel_mps=objects[:, 2:4],
        cov_m2=objects[:, 4:8].reshape(k, 2, 2),
        vel_cov_m2ps2=objects[:, 8:12].reshape(k, 2, 2),
        pos_vel_cov_m2ps=objects[:, 12:16].reshape(k, 2, 2),
        age_s=objects[:, 16],
        obj_type=table[:, _COLUMN["objType"]],
        msg_count=message["msgCnt"],
    )
    sf.__dict__["packed"] = objects  # `packed`'s value already (its fields are views of it): not made twice
    return sf


def low_resolution(sf: Superframe, max_objects: int) -> Superframe:
    """A copy with only the `max_objects` objects nearest the sender, in their original order.

    Thesis §6.1.3: a low-resolution copy goes over DSRC while the full message goes over cellular.
    """
    if max_objects < 0:
        raise ValueError(f"max_objects must be >= 0, got {max_objects}")
    distance2_m2 = np.sum((sf.xy_m - (sf.ref_x_m, sf.ref_y_m)) ** 2, axis=1)
    keep = np.sort(np.argsort(distance2_m2, kind="stable")[:max_objects])
    return replace(sf, **{name: getattr(sf, name)[keep] for name in _PER_OBJECT})


def _covariance_units(cov_m2: np.ndarray) -> np.ndarray:
    """(k, 3) varX, varY, covXY in 0.01 m^2 that are never less uncertain than `cov_m2` below saturation.

    Variances round up and saturate at VAR_SATURATED_M2; covXY keeps the given correlation on the
    sent variances and rounds toward zero (clipped to +-327.67 m^2), so the sent matrix stays
    positive semi-definite. NaN variances are sent saturated, a NaN correlation as 0.
    """
    var_m2 = np.diagonal(cov_m2, axis1=1, axis2=2)
    var_units = quantise(var_m2, 0.01, 0, 65535, 65535, rounding=_round_up)
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = np.clip(cov_m2[:, 0, 1] / np.sqrt(var_m2[:, 0] * var_m2[:, 1]), -1.0, 1.0)
    cov_units = quantise(
        correlation * np.sqrt(var_units[:, 0] * var_units[:, 1]), 1.0, -32767, 32767, 0, rounding=np.trunc
    )
    return np.column_stack([var_units, cov_units])


def _velocity_given_position_units(
    pos_units: np.ndarray, vel_cov_m2ps2: np.ndarray, pos_vel_cov_m2ps: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(k, 4) gainXX..gainYY in 0.001 /s and (k, 3) velVarX, velVarY, velCovXY in 0.01 m^2/s^2: the
    velocity's regression G = Pvp Pp^-1 on the position covariance as sent (`pos_units`, pseudo-inverse
    where singular) and the covariance left, Pv - G Pp G^T with the sent G, sent as `_covariance_units`
    sends a position covariance (rounded up, positive semi-definite), so that the decoded Pv and Pvp are
    the given ones within the units. NaN anywhere sends G = 0 and a saturated velocity variance."""
    sent_pos = _symmetric(*pos_units.T) * 0.01
    vel_pos = np.swapaxes(pos_vel_cov_m2ps, 1, 2)
    finite = np.isfinite(vel_pos).all(axis=(1, 2)) & np.isfinite(vel_cov_m2ps2).all(axis=(1, 2))
    gain_ps = np.zeros_like(vel_pos)
    if finite.any():
        gain_ps[finite] = vel_pos[finite] @ _symmetric_inverse(sent_pos[finite])
    gain_units = quantise(gain_ps.reshape(-1, 4), 0.001, -32767, 32767, 0)
    gain_ps = gain_units.reshape(-1, 2, 2) * 0.001
    left = vel_cov_m2ps2 - gain_ps @ sent_pos @ gain_ps.transpose(0, 2, 1)
    left[~finite] = np.nan
    return gain_units, _covariance_units(0.5 * (left + left.transpose(0, 2, 1)))


def _symmetric_inverse(m: np.ndarray) -> np.ndarray:
    """(k, 2, 2) inverses of symmetric 2x2 matrices, pseudo-inverses where singular (an SVD for every
    matrix costs ~0.5 ms for a superframe's objects, the closed form a few microseconds)."""
    regular = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] ** 2 > 0
    out = np.empty_like(m)
    out[regular] = inv2(m[regular])
    if not regular.all():
        out[~regular] = np.linalg.pinv(m[~regular], hermitian=True)
    return out


def _symmetric(var_x: np.ndarray, var_y: np.ndarray, cov_xy: np.ndarray) -> np.ndarray:
    """(k, 2, 2) symmetric matrices from their (k,) variances and covariance."""
    return np.stack([var_x, cov_xy, cov_xy, var_y], axis=1).reshape(-1, 2, 2)


def _round_up(units: np.ndarray) -> np.ndarray:
    """Ceiling that keeps exact multiples (0.07 / 0.01 = 7.000000000000001) where they are."""
    return np.ceil(units - 1e-9)
