"""Areas (coverage holes, DSRC dead zones): polygons, rectangles or road intervals on an edge."""

import numpy as np

from desim.config import Zone


class Zones:
    """Vectorised membership test for a list of zones."""

    def __init__(self, zones: list[Zone]):
        self.zones = list(zones)
        self._polygons = [_polygon(z.polygon_m) if z.polygon_m else None for z in self.zones]

    def __bool__(self) -> bool:
        return bool(self.zones)

    def contains(self, xy_m: np.ndarray, edge_ids: list[str] | None = None, lane_pos_m=None) -> np.ndarray:
        """Boolean (n,): which points lie in any zone (road intervals need lane ids and lane positions)."""
        xy_m = np.asarray(xy_m, dtype=float).reshape(-1, 2)
        inside = np.zeros(len(xy_m), dtype=bool)
        for zone, polygon in zip(self.zones, self._polygons, strict=True):
            if zone.edge is not None:
                if edge_ids is None:
                    continue
                on_edge = np.array([lane.rsplit("_", 1)[0] == zone.edge for lane in edge_ids], dtype=bool)
                inside |= on_edge & (lane_pos_m >= zone.from_m) & (lane_pos_m <= zone.to_m)
            elif polygon is not None:
                inside |= polygon.contains_points(xy_m)
            else:
                x, y = xy_m[:, 0], xy_m[:, 1]
                inside |= (
                    (x >= zone.x_min_m) & (x <= zone.x_max_m) & (y >= zone.y_min_m) & (y <= zone.y_max_m)
                )
        return inside


def _polygon(vertices_m):
    """matplotlib's Path of a polygon zone (imported here: ~60 ms of every run's start, and most runs have no
    polygon zone)."""
    from matplotlib.path import Path as PolygonPath

    return PolygonPath(np.asarray(vertices_m))
