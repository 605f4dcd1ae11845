"""Ground-truth grading of an AV's map against SUMO (README: "FN events and their verdicts").

An estimate matches a real vehicle when it lies within `tolerance_m` of the vehicle's rectangle
(a LIDAR cluster's centroid sits on the visible side of a vehicle, not at its centre, so the
distance is to the box, 0 inside it).
- Local miss: a real vehicle within `range_m` (the LIDAR range, perception.max_range_m) of the AV whose
  local map has no estimate matching it (missed), or whose best local estimate is uncertain beyond
  `sigma_tolerance_m` (mis-estimated).
  Every local miss is recorded in `detections`, with `covering_avs` (AVs whose superframe reached
  the AV within fusion.window_s and whose reference position is within `range_m` of the vehicle)
  and `seen_by_avs` (those of them whose LIDAR hit the vehicle in the frame of that superframe).
- FN event (summary `fn_events`, `success_pct`): a local miss with `seen_by_avs >= 1`, i.e. in an
  interaction: the thesis judges an FN only where another AV's shared view holds the region (3.2
  step 4: "a comparison can be made only in regions that are observable to the other agents"; 4.1.1:
  a reading is an FN "if this reading can be corrected by the fused map data"; 5: FNs "resolved due
  to the interaction"). Misses nobody else observed (`*_all` keys) cannot be resolved by sharing.
- Passed: after the fusion decision the AV's map holds a matching estimate with a sigma within
  tolerance; failed otherwise.
- Ghost: an object the AV accepted from the fused map (case a) or a correction it accepted (case c)
  that matches no real vehicle.
"""

import numpy as np

TOLERANCE_M = 1.5
"""Design choice: an estimate within 1.5 m of a vehicle's box is that vehicle (half a lane width)."""
SIGMA_TOLERANCE_M = 2.0
"""Design choice: a position sigma above 2 m (largest axis) is too uncertain to count as seen."""


def best_match(distance_m: np.ndarray, sigma_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per vehicle (column): the distance of the nearest estimate and its sigma (inf/nan if none)."""
    if distance_m.shape[0] == 0:
        n = distance_m.shape[1]
        return np.full(n, np.inf), np.full(n, np.nan)
    nearest = np.argmin(distance_m, axis=0)
    return distance_m[nearest, np.arange(distance_m.shape[1])], sigma_m[nearest]
