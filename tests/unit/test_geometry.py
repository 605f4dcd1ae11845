"""desim.geometry.Motion: positions of some rows are those of all rows, whatever stops."""

import numpy as np

from desim.geometry import Motion


def test_positions_of_some_rows_equal_those_of_all_rows():
    rng = np.random.default_rng(3)
    n = 40
    z0 = rng.uniform(-500, 500, n) + 1j * rng.uniform(-500, 500, n)
    speed, accel, heading = rng.uniform(0, 35, n), rng.uniform(-8, 3, n), rng.uniform(-np.pi, np.pi, n)
    motion = Motion(10.0, z0, speed, accel, heading)
    rows = np.array([3, 17, 0, 39])
    for t_s in (9.0, 10.0, 10.05, 10.1, 14.0):  # before t0, at it, before and after some vehicles stop
        np.testing.assert_array_equal(motion.at_rows(t_s, rows), motion.at(t_s)[rows])
        assert motion.at_rows(t_s, 17) == motion.at(t_s)[17]
    stopped = speed / np.maximum(-accel, 1e-9) < 4.0
    late, later = motion.at(14.0), motion.at(20.0)
    np.testing.assert_allclose(late[stopped & (accel < 0)], later[stopped & (accel < 0)])  # they stay stopped
