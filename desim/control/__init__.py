"""Closing the loop: AVs drive on their own perceived world (car following, lane changes, yielding)."""

from desim.control.geometry import VehicleFrame, approaching_conflict, nearest_per_owner, to_vehicle_frame
from desim.control.models import IDM_DELTA, MOBIL_SAFE_DECEL_MPS2, IdmParams, gap_accepted, idm_accel

__all__ = [
    "IDM_DELTA",
    "MOBIL_SAFE_DECEL_MPS2",
    "IdmParams",
    "VehicleFrame",
    "approaching_conflict",
    "gap_accepted",
    "idm_accel",
    "nearest_per_owner",
    "to_vehicle_frame",
]
