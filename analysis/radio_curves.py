"""Radio curves of a scenario (`desim radio SCENARIO`): reception probability and mean received power
against distance for each DSRC channel's configured models, and the airtime of each message class.

A curve is what the medium (desim.net.medium) decides for one isolated frame: no interference, so the
SINR is the received power over the noise floor. The medium delivers a frame only if both the mean
power with shadowing (else below_sensitivity) and the power with fading (else fading) pass the
reception model. Without shadowing or blockage and with Nakagami-family fading this has a closed form:
with the effective threshold x (sensitivity for the `sensitivity` model, max(sensitivity, noise +
SINR threshold of the rate) for `sinr`) and the mean power W = Pt - PL(d),

    P(d) = 1[W >= x] * gammaincc(m(d), m(d) x / W)   (m = inf, no fading: the step 1[W >= x]).

The indicator is the medium's below_sensitivity rule: fading never rescues a frame whose mean power
fails. Every other configuration is estimated by Monte Carlo with the channel's own models, drawing
shadowing (and, with vehicle_blockage, the NLOSv loss of a link behind one vehicle) and fading and
calling the reception model exactly as the medium does.
"""

import csv
from pathlib import Path

import numpy as np

from analysis.plotting import new_figure, save_figure
from desim.config import ChannelSection, ModelSpec, RadioSection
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
from desim.net.medium import Channel
from radio_models import wave1609
from radio_models.phy80211p import airtime_s, dbm_to_mw, nakagami_reception_probability

CLOSED_FORM, MONTE_CARLO = "closed_form", "monte_carlo"
CLOSED_FORM_FADING = ("no_fading", "rayleigh", "nakagami")
CLOSED_FORM_RECEPTION = ("sensitivity", "sinr")
SUPERFRAME_OBJECTS = (0, 1, 5, 10, 20, 50)
LEVELS = (0.9, 0.5)
"""Reception probabilities whose first crossing `write_radio_report` reports."""
CURVE_COLUMNS = ("distance_m", "mean_rx_dbm", "reception_probability", "method", "monte_carlo_sigma")
AIRTIME_COLUMNS = ("cls", "channel", "objects", "payload_bytes", "mpdu_bytes", "rate_mbps", "airtime_us")
MAX_LINKS_PER_CALL = 65_536
"""Monte Carlo links drawn per model call (bounds memory of field-based shadowing models)."""
FIELD_EXTENT_M = 100_000.0
"""Monte Carlo links are placed uniformly in a square this wide, so spatially correlated shadowing
fields give independent draws (its decorrelation distances are tens of metres)."""


def _channel(cfg: ChannelSection) -> Channel:
    """The channel's models built exactly as the medium builds them (its rng is not used here)."""
    return Channel("analysis", cfg, np.random.default_rng(0))


def has_closed_form(cfg: ChannelSection) -> bool:
    """Whether the channel's isolated-frame reception probability has the closed form above."""
    return (
        cfg.shadowing.type == "no_shadowing"
        and not cfg.vehicle_blockage
        and cfg.fading.type in CLOSED_FORM_FADING
        and cfg.reception.type in CLOSED_FORM_RECEPTION
    )


def effective_threshold_dbm(cfg: ChannelSection) -> float | None:
    """Least power an isolated frame needs: sensitivity, and for `sinr` also noise + the rate's threshold.

    None for a reception model without a known threshold (its curves are Monte Carlo estimates).
    """
    channel = _channel(cfg)
    return _threshold_dbm(channel)


def _threshold_dbm(channel: Channel) -> float | None:
    reception = channel.reception
    if channel.cfg.reception.type == "sensitivity":
        return float(reception.sensitivity_dbm)
    if channel.cfg.reception.type == "sinr":
        sinr_threshold_db = float(reception.threshold_db(channel.cfg.rate_mbps))
        return max(float(reception.sensitivity_dbm), channel.noise_dbm + sinr_threshold_db)
    return None


def channel_curves(
    channel: ChannelSection,
    distances_m: np.ndarray,
    rng: np.random.Generator,
    n_monte_carlo: int = 2000,
    *,
    force_monte_carlo: bool = False,
) -> dict[str, np.ndarray | str]:
    """Mean received power and isolated-frame reception probability at each distance.

    Keys: distance_m, mean_rx_dbm (tx power - path loss, no shadowing or fading), reception_probability,
    method ("closed_form" or "monte_carlo"), and for Monte Carlo monte_carlo_sigma (binomial standard
    error sqrt(p (1 - p) / n)). `force_monte_carlo` estimates even when a closed form exists.
    """
    ch = _channel(channel)
    d = np.asarray(distances_m, dtype=float).reshape(-1)
    mean_rx_dbm = channel.tx_power_dbm - ch.pathloss.loss_db(d)
    if has_closed_form(channel) and not force_monte_carlo:
        threshold_mw = dbm_to_mw(_threshold_dbm(ch))
        mean_mw = dbm_to_mw(mean_rx_dbm)
        with np.errstate(divide="ignore", invalid="ignore"):
            faded = nakagami_reception_probability(ch.fading.m(d), threshold_mw, mean_mw)
        probability = np.where(mean_mw >= threshold_mw, np.nan_to_num(faded, nan=0.0), 0.0)
        return {
            "distance_m": d,
            "mean_rx_dbm": mean_rx_dbm,
            "reception_probability": probability,
            "method": CLOSED_FORM,
        }
    if n_monte_carlo < 1:
        raise ValueError(f"n_monte_carlo={n_monte_carlo!r} is not allowed; allowed: an integer >= 1")
    received = np.empty(len(d))
    chunk = max(1, MAX_LINKS_PER_CALL // n_monte_carlo)
    for start in range(0, len(d), chunk):
        part = slice(start, start + chunk)
        received[part] = _received_counts(ch, d[part], mean_rx_dbm[part], n_monte_carlo, rng)
    probability = received / n_monte_carlo
    return {
        "distance_m": d,
        "mean_rx_dbm": mean_rx_dbm,
        "reception_probability": probability,
        "method": MONTE_CARLO,
        "monte_carlo_sigma": np.sqrt(probability * (1.0 - probability) / n_monte_carlo),
    }


def _received_counts(
    ch: Channel, d: np.ndarray, mean_rx_dbm: np.ndarray, n: int, rng: np.random.Generator
) -> np.ndarray:
    """Frames received out of n isolated frames at each distance, decided as the medium decides them."""
    shape = (n, len(d))
    distance_m = np.broadcast_to(d, shape)
    tx_xy = rng.uniform(0.0, FIELD_EXTENT_M, (*shape, 2))
    bearing = rng.uniform(0.0, 2.0 * np.pi, shape)
    rx_xy = tx_xy + np.stack((np.cos(bearing), np.sin(bearing)), axis=-1) * distance_m[..., None]
    mean_dbm = mean_rx_dbm - ch.shadowing.sample_db(tx_xy, rx_xy, rng)
    if ch.blockage is not None:  # a link whose line of sight crosses one other vehicle (NLOSv)
        mean_dbm = mean_dbm - ch.blockage.sample_db(tx_xy, rx_xy, rng, np.ones(shape, dtype=np.int64))
    gain = ch.fading.sample_gain(distance_m, rng)
    rx_dbm = mean_dbm + 10.0 * np.log10(np.maximum(gain, 1e-30))
    rate = ch.cfg.rate_mbps
    # medium._decide: the mean power with shadowing (below_sensitivity) and the faded power (fading)
    ok = ch.reception.received(mean_dbm, mean_dbm - ch.noise_dbm, rate)
    ok &= ch.reception.received(rx_dbm, rx_dbm - ch.noise_dbm, rate)
    ok &= np.isfinite(mean_dbm)  # out_of_range
    return ok.sum(axis=0)


def _typical_bsm_payload(geo: GeoReference) -> bytes:
    """BSMcoreData of a passenger car 120 m east of the origin at 50 km/h (values are illustrative)."""
    fields = bsm_fields(
        ["veh_0"],
        np.array([120.0]),
        np.array([-40.0]),
        np.array([0.3]),  # heading, rad counter-clockwise from east
        np.array([13.9]),  # 50 km/h
        np.array([0.4]),
        np.array([4.6]),  # length
        np.array([1.8]),  # width
        12.3,
        5,
        geo,
    )
    return encode_bsm(fields, 0)


def _typical_superframe(n_objects: int, seed: int = 0) -> Superframe:
    """An AV's object list: n vehicles within 120 m LIDAR range (thesis 4.1), 0.3 m position sigma."""
    g = np.random.default_rng(seed)
    ref = np.array([812.3, -95.7])
    radius = 120.0 * np.sqrt(g.uniform(0.0, 1.0, n_objects))
    angle = g.uniform(0.0, 2.0 * np.pi, n_objects)
    heading = g.choice([0.0, np.pi / 2, np.pi, -np.pi / 2], n_objects) + g.normal(0.0, 0.05, n_objects)
    speed = g.uniform(0.0, 30.0, n_objects)
    cov = np.zeros((n_objects, 2, 2))
    cov[:, 0, 0], cov[:, 1, 1] = g.uniform(0.05, 0.4, n_objects), g.uniform(0.05, 0.4, n_objects)
    cov[:, 0, 1] = cov[:, 1, 0] = 0.3 * np.sqrt(cov[:, 0, 0] * cov[:, 1, 1]) * g.uniform(-1.0, 1.0, n_objects)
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


def first_below(distance_m: np.ndarray, probability: np.ndarray, level: float) -> float | None:
    """First distance where the probability is below `level` (None if it never is)."""
    below = np.flatnonzero(np.asarray(probability) < level)
    return float(np.asarray(distance_m)[below[0]]) if len(below) else None


def stays_below(distance_m: np.ndarray, probability: np.ndarray, level: float) -> float | None:
    """First distance from which the probability stays below `level` to the end of the grid (None: never)."""
    at_or_above = np.flatnonzero(np.asarray(probability) >= level)
    d = np.asarray(distance_m)
    if not len(at_or_above):
        return float(d[0]) if len(d) else None
    return float(d[at_or_above[-1] + 1]) if at_or_above[-1] + 1 < len(d) else None


def _describe(spec: ModelSpec) -> str:
    params = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in spec.params.items())
    return f"{spec.type}({params})" if params else spec.type


def describe_channel(kind: str, cfg: ChannelSection) -> str:
    """One-line label: channel, frequency, rate, power and its four models."""
    ghz = wave1609.channel_frequency_hz(cfg.number) / 1e9
    blockage = ", NLOSv blockage (1 vehicle)" if cfg.vehicle_blockage else ""
    return (
        f"{kind.upper()} {cfg.number} ({ghz:.3f} GHz), {cfg.rate_mbps:g} Mb/s, {cfg.tx_power_dbm:g} dBm: "
        f"{_describe(cfg.pathloss)}, {_describe(cfg.shadowing)}, {_describe(cfg.fading)}, "
        f"{_describe(cfg.reception)}{blockage}"
    )


def _write_curve_csv(path: Path, curves: dict) -> None:
    sigma = curves.get("monte_carlo_sigma")
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CURVE_COLUMNS)
        for i, d in enumerate(curves["distance_m"]):
            writer.writerow(
                (
                    f"{d:g}",
                    f"{curves['mean_rx_dbm'][i]:.4f}",
                    f"{curves['reception_probability'][i]:.6f}",
                    curves["method"],
                    "" if sigma is None else f"{sigma[i]:.6f}",
                )
            )


def _write_airtime_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=AIRTIME_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if row[k] is None else row[k] for k in AIRTIME_COLUMNS})


def _wrap(text: str, width: int = 70) -> str:
    """Break a label at ', ' so each line stays within `width` characters."""
    lines, line = [], ""
    for part in text.split(", "):
        candidate = f"{line}, {part}" if line else part
        if line and len(candidate) > width:
            lines.append(line + ",")
            line = part
        else:
            line = candidate
    return "\n".join([*lines, line])


def _plot(path: Path, radio: RadioSection, curves: dict[str, dict], summary: dict) -> None:
    fig = new_figure(13.0, 9.0)
    axes = fig.subplots(2, 2, sharex=True)
    for col, kind in enumerate(("cch", "sch")):
        cfg, c = getattr(radio, kind), curves[kind]
        ch = _channel(cfg)
        d, p = c["distance_m"], c["reception_probability"]
        top, bottom = axes[0, col], axes[1, col]
        label = "closed form" if c["method"] == CLOSED_FORM else "Monte Carlo"
        top.plot(d, p, color="C0", label=f"reception probability ({label})")
        if "monte_carlo_sigma" in c:
            s = c["monte_carlo_sigma"]
            top.fill_between(
                d, p - 2 * s, p + 2 * s, color="C0", alpha=0.25, lw=0, label="+-2 standard errors"
            )
        for level, style in zip(LEVELS, (":", "--"), strict=True):
            at = summary[kind][f"below_{level:g}_m"]
            top.axhline(level, color="grey", lw=0.8, ls=style)
            if at is not None:
                top.axvline(at, color="grey", lw=0.8, ls=style, label=f"first P < {level:g} at {at:g} m")
        top.set_ylim(-0.02, 1.02)
        top.set_ylabel("reception probability (no interference)")
        top.set_title(_wrap(describe_channel(kind, cfg)), fontsize=9)
        top.legend(fontsize=8, loc="upper right")
        top.grid(alpha=0.3)

        finite = np.isfinite(c["mean_rx_dbm"])
        bottom.plot(d[finite], c["mean_rx_dbm"][finite], color="C1", label="mean received power (Pt - PL)")
        bottom.axhline(
            ch.sensitivity_dbm, color="C3", ls="--", label=f"sensitivity {ch.sensitivity_dbm:g} dBm"
        )
        threshold = _threshold_dbm(ch)
        if threshold is not None and threshold > ch.sensitivity_dbm + 1e-9:
            bottom.axhline(
                threshold, color="C2", ls="-.", label=f"noise + SINR threshold {threshold:.1f} dBm"
            )
        bottom.axhline(ch.noise_dbm, color="grey", ls=":", label=f"noise floor {ch.noise_dbm:.1f} dBm")
        if finite.any():
            low = min(float(c["mean_rx_dbm"][finite].min()), ch.noise_dbm) - 5.0
            bottom.set_ylim(max(low, ch.noise_dbm - 40.0), float(c["mean_rx_dbm"][finite].max()) + 5.0)
        bottom.set_xlabel("distance (m)")
        bottom.set_ylabel("mean received power (dBm)")
        bottom.legend(fontsize=8, loc="upper right")
        bottom.grid(alpha=0.3)
    fig.suptitle("DSRC channels: isolated-frame reception and mean received power against distance")
    save_figure(fig, path)


def write_radio_report(
    radio: RadioSection, out_dir: Path, max_distance_m: float = 1500.0, n_points: int = 151, seed: int = 1
) -> dict:
    """Write radio_cch.csv, radio_sch.csv, airtime.csv and radio.png into out_dir; return a summary.

    Summary: {"cch": {...}, "sch": {...}, "paths": {name: Path}}, each channel with its number,
    method, label (models), below_0.9_m / below_0.5_m: the first distance of the grid
    (0..max_distance_m, n_points) where the reception probability is below 0.9 / 0.5 (None: never),
    and stays_below_0.9_m / stays_below_0.5_m: the first from which it stays below (two-ray notches
    and Nakagami breakpoints can make it dip and recover).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    distances_m = np.linspace(0.0, max_distance_m, n_points)
    streams = np.random.SeedSequence(seed).spawn(2)
    curves, summary, paths = {}, {}, {}
    for kind, stream in zip(("cch", "sch"), streams, strict=True):
        cfg = getattr(radio, kind)
        c = curves[kind] = channel_curves(cfg, distances_m, np.random.default_rng(stream))
        summary[kind] = {
            "number": cfg.number,
            "method": c["method"],
            "label": describe_channel(kind, cfg),
        }
        for level in LEVELS:
            summary[kind][f"below_{level:g}_m"] = first_below(
                c["distance_m"], c["reception_probability"], level
            )
            summary[kind][f"stays_below_{level:g}_m"] = stays_below(
                c["distance_m"], c["reception_probability"], level
            )
        paths[f"radio_{kind}.csv"] = out_dir / f"radio_{kind}.csv"
        _write_curve_csv(paths[f"radio_{kind}.csv"], c)
    paths["airtime.csv"] = out_dir / "airtime.csv"
    _write_airtime_csv(paths["airtime.csv"], airtimes(radio))
    paths["radio.png"] = out_dir / "radio.png"
    _plot(paths["radio.png"], radio, curves, summary)
    summary["paths"] = paths
    return summary


__all__ = [
    "airtimes",
    "channel_curves",
    "describe_channel",
    "effective_threshold_dbm",
    "first_below",
    "has_closed_form",
    "stays_below",
    "write_radio_report",
]
