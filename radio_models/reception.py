"""Reception decisions: `received(rx_power_dbm, sinr_db, rate_mbps)` -> bool array (broadcasting).

Optional `min_power_dbm(noise_dbm, rate_mbps)`: the least power received without interference, so that
received(p, p - noise) == (p >= min_power_dbm) (the medium then decides by one comparison).
"""

from functools import cached_property

import numpy as np

from radio_models.derived import Derived
from radio_models.phy80211p import RATES_MBPS, rate_index, scalar_lookup
from radio_models.registry import model
from radio_models.validate import Model, check_real, real


@model("reception", "sensitivity")
class Sensitivity(Model):
    """Received iff power >= sensitivity, SINR ignored; -92 dBm at 6 Mb/s (u-blox VERA-P1) [REFERENCE PHY]."""

    sensitivity_dbm: float = real(-92.0)

    def min_power_dbm(self, noise_dbm: float, rate_mbps) -> float:
        """Least power received without interference: the sensitivity."""
        return float(self.sensitivity_dbm)

    def received(self, rx_power_dbm, sinr_db, rate_mbps) -> np.ndarray:
        power = np.asarray(rx_power_dbm)
        if np.ndim(rate_mbps) == 0 and np.shape(sinr_db) == power.shape:  # nothing to broadcast
            return power >= self.sensitivity_dbm
        power, _, _ = np.broadcast_arrays(power, sinr_db, rate_mbps)
        return power >= self.sensitivity_dbm


@model("reception", "sinr")
class Sinr(Derived):
    """Received iff power >= sensitivity and SINR >= the rate's threshold [IEEE 802.11-2007 17.3.10.1]."""

    sensitivity_dbm: float = real(-92.0)
    """u-blox VERA-P1 at 6 Mb/s [REFERENCE PHY]."""
    thresholds_db: tuple[float, ...] = (10.0, 11.0, 13.0, 15.0, 18.0, 22.0, 26.0, 27.0)
    """One per rate of RATES_MBPS (3..27 Mb/s): minimum sensitivity - (-95 dBm) [REFERENCE PHY]."""

    def __post_init__(self) -> None:
        super().__post_init__()
        values = self.thresholds_db
        if isinstance(values, str | bytes) or np.ndim(values) != 1 or len(values) != len(RATES_MBPS):
            raise ValueError(
                f"thresholds_db={values!r} is not allowed; allowed: {len(RATES_MBPS)} numbers, "
                f"one per rate {', '.join(f'{r:g}' for r in RATES_MBPS)} Mb/s"
            )
        for rate, value in zip(RATES_MBPS, values, strict=True):
            check_real(f"thresholds_db[{rate:g} Mb/s]", value)
        object.__setattr__(self, "thresholds_db", tuple(float(v) for v in values))

    @cached_property
    def _threshold_by_rate(self) -> dict[float, np.float64]:
        return {rate: np.float64(value) for rate, value in zip(RATES_MBPS, self.thresholds_db, strict=True)}

    def threshold_db(self, rate_mbps) -> np.ndarray:
        """SINR threshold of each rate; a rate not in the 802.11p table raises ValueError."""
        threshold = scalar_lookup(self._threshold_by_rate, rate_mbps)
        if threshold is not None:
            return threshold
        return np.asarray(self.thresholds_db)[rate_index(rate_mbps)]

    def min_power_dbm(self, noise_dbm: float, rate_mbps) -> float:
        """Least power received without interference (SINR = SNR): max(sensitivity, noise + threshold)."""
        return max(float(self.sensitivity_dbm), float(noise_dbm + self.threshold_db(rate_mbps)))

    def received(self, rx_power_dbm, sinr_db, rate_mbps) -> np.ndarray:
        return (np.asarray(rx_power_dbm) >= self.sensitivity_dbm) & (
            np.asarray(sinr_db) >= self.threshold_db(rate_mbps)
        )
