"""Reception probability and mean received power against distance of one DSRC channel's models.

A curve is what the medium (desim.net.medium) decides for one isolated frame: no interference, so the
SINR is the received power over the noise floor.

- Step reception models (`sensitivity`, `sinr`): a frame is delivered only if both the mean power with
  shadowing (else below_sensitivity) and the power with fading (else fading) pass the model. Without
  shadowing or blockage and with Nakagami-family fading this has a closed form: with the effective
  threshold x (sensitivity for `sensitivity`, max(sensitivity, noise + SINR threshold of the rate) for
  `sinr`) and the mean power W = Pt - PL(d),

      P(d) = 1[W >= x] * gammaincc(m(d), m(d) x / W)   (m = inf, no fading: the step 1[W >= x]).

- Error-rate models (radio_models.error_rate): a frame is delivered if its faded power is detected and
  it then decodes, with the model's frame success probability at its SNR for a frame of the model's
  reference_bytes (desim.net.error_reception); estimated by Monte Carlo over shadowing and fading, each
  draw contributing its success probability.

Every configuration without a closed form is estimated by Monte Carlo with the channel's own models,
drawing shadowing (and, with vehicle_blockage, the NLOSv loss of a link behind one vehicle) and fading
and calling the reception model exactly as the medium does.
"""

import numpy as np

from desim.config import ChannelSection
from desim.net.medium import Channel
from radio_models.error_rate import ErrorRateModel
from radio_models.phy80211p import SERVICE_BITS, TAIL_BITS, dbm_to_mw, nakagami_reception_probability

CLOSED_FORM, MONTE_CARLO = "closed_form", "monte_carlo"
CLOSED_FORM_FADING = ("no_fading", "rayleigh", "nakagami")
CLOSED_FORM_RECEPTION = ("sensitivity", "sinr")
MAX_LINKS_PER_CALL = 65_536
"""Monte Carlo links drawn per model call (bounds memory of field-based shadowing models)."""
FIELD_EXTENT_M = 100_000.0
"""Monte Carlo links are placed uniformly in a square this wide, so spatially correlated shadowing
fields give independent draws (its decorrelation distances are tens of metres)."""


def build_channel(cfg: ChannelSection) -> Channel:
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
    channel = build_channel(cfg)
    return threshold_dbm(channel)


def threshold_dbm(channel: Channel) -> float | None:
    """effective_threshold_dbm of an already built channel (dBm; None without a known threshold)."""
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
    ch = build_channel(channel)
    d = np.asarray(distances_m, dtype=float).reshape(-1)
    mean_rx_dbm = channel.tx_power_dbm - ch.pathloss.loss_db(d)
    if has_closed_form(channel) and not force_monte_carlo:
        threshold_mw = dbm_to_mw(threshold_dbm(ch))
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
    rate, model = ch.cfg.rate_mbps, ch.reception
    if isinstance(model, ErrorRateModel):  # error_reception: detection, then the frame's success rate
        bits = SERVICE_BITS + 8 * model.reference_bytes + TAIL_BITS
        snr_db = rx_dbm - ch.noise_dbm
        ok = np.where(model.detected(rx_dbm, snr_db), model.frame_success(snr_db, bits, rate), 0.0)
    else:  # step_reception: the mean power with shadowing (below_sensitivity), the faded power (fading)
        ok = model.received(mean_dbm, mean_dbm - ch.noise_dbm, rate)
        ok &= model.received(rx_dbm, rx_dbm - ch.noise_dbm, rate)
    ok = np.where(np.isfinite(mean_dbm), ok, 0.0)  # out_of_range
    return ok.sum(axis=0)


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
