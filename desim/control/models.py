"""Driver models on arrays: IDM car following and MOBIL's safety criterion for gap acceptance."""

from dataclasses import dataclass

import numpy as np

IDM_DELTA = 4.0
"""IDM acceleration exponent (Treiber, Hennecke & Helbing 2000, Phys. Rev. E 62: delta = 4)."""
MOBIL_SAFE_DECEL_MPS2 = 4.0
"""MOBIL safety criterion b_safe (Kesting, Treiber & Helbing 2007, Transp. Res. Rec. 1999: 4 m/s^2)."""

Value = float | np.ndarray
"""One value, or one per vehicle (broadcast against the speeds)."""


@dataclass(frozen=True, slots=True)
class IdmParams:
    """The parameters of an IDM driver (Treiber et al. 2000)."""

    v0_mps: Value
    """Desired speed v0."""
    a_mps2: Value
    """Maximum acceleration a."""
    b_mps2: Value
    """Comfortable deceleration b."""
    t_headway_s: Value
    """Desired time headway T."""
    s0_m: Value
    """Jam distance s0."""


def idm_accel(v_mps, v_lead_mps, gap_m, driver: IdmParams, *, delta: float = IDM_DELTA) -> np.ndarray:
    """IDM acceleration (Treiber et al. 2000), element-wise; an infinite gap is a free road.

    a [1 - (v/v0)^delta - (s*/s)^2], s* = s0 + max(0, v T + v dv / (2 sqrt(a b))), dv = v - v_lead.
    A gap <= 0 gives a huge deceleration (a collision is unavoidable; the caller clips it to the emergency
    deceleration). Speeds in m/s, gaps in m, broadcast together; returns m/s^2.
    """
    v = np.asarray(v_mps, dtype=float)
    a = np.asarray(driver.a_mps2, dtype=float)
    free = 1.0 - (v / np.maximum(driver.v0_mps, 1e-9)) ** delta
    dynamic = v * driver.t_headway_s + v * (v - v_lead_mps) / (2.0 * np.sqrt(a * driver.b_mps2))
    s_star = driver.s0_m + np.maximum(0.0, dynamic)
    interaction = (s_star / np.maximum(gap_m, 1e-9)) ** 2  # an infinite gap: 0
    return a * (free - interaction)


def gap_accepted(
    v_mps,
    v_front_mps,
    gap_front_m,
    v_rear_mps,
    gap_rear_m,
    driver: IdmParams,
    *,
    safe_decel_mps2: float = MOBIL_SAFE_DECEL_MPS2,
) -> np.ndarray:
    """MOBIL's safety criterion on the target lane (Kesting et al. 2007), element-wise.

    Accept when both gaps are positive and neither the changer behind its new leader nor the new
    follower behind the changer must brake harder than safe_decel_mps2 (IDM accelerations with the
    default delta; the follower is given the changer's own IDM parameters: an AV does not know other
    drivers' ones). Infinite gaps mean no vehicle there. Returns a bool array.
    """
    own = idm_accel(v_mps, v_front_mps, gap_front_m, driver)
    follower = idm_accel(v_rear_mps, v_mps, gap_rear_m, driver)
    positive = (np.asarray(gap_front_m) > 0) & (np.asarray(gap_rear_m) > 0)
    return positive & (own >= -safe_decel_mps2) & (follower >= -safe_decel_mps2)
