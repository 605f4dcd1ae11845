"""An AV's object list as the superframe it sends: its own pose as reference, vehicles as Gaussians."""

import numpy as np

from desim.messages import ObjectType, Superframe, temporary_id


def superframe_of(
    world, row: int, t_s: float, *, object_ids, xy_m, vel_mps, cov_m2, vel_cov_m2ps2, pos_vel_cov_m2ps, age_s
) -> Superframe:
    """The superframe of the AV in World row `row` at t_s (every object a vehicle, thesis 4.1.2); its
    reference position is the AV's at t_s (extrapolated from the last SUMO step)."""
    ref_m = world.motion().at_rows(t_s, row)
    return Superframe(
        sender_id=temporary_id(world.ids[row]),
        t_s=t_s,
        ref_x_m=float(ref_m.real),
        ref_y_m=float(ref_m.imag),
        ref_heading_rad=float(world.heading_rad[row]),
        object_ids=np.asarray(object_ids, dtype=np.int64) % 65536,
        xy_m=xy_m,
        vel_mps=vel_mps,
        cov_m2=cov_m2,
        vel_cov_m2ps2=vel_cov_m2ps2,
        pos_vel_cov_m2ps=pos_vel_cov_m2ps,
        age_s=age_s,
        obj_type=np.full(len(xy_m), int(ObjectType.VEHICLE)),
    )
