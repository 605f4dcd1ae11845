"""The spatial index of the listeners finds every device within range of a sender, at any instant of
the World step (moving, braking and standing devices), so indexed and full passes give the same
candidates."""

import numpy as np

from desim.net.listeners import Listeners
from tests.unit.net.harness import moving_devices


def test_index_finds_every_listener_in_range_during_the_step():
    rng = np.random.default_rng(4)
    devices = moving_devices(2000, rng)
    listeners = Listeners((), devices, np.arange(2000))
    for t_s in (0.0, 0.03, 0.1, 0.25):
        z = listeners.motion.at(t_s)
        for sender in rng.integers(0, 2000, 20):
            range_m = float(rng.uniform(50.0, 1500.0))
            truth = np.flatnonzero(np.abs(z - z[sender]) <= range_m)
            found = listeners.near(z[sender], range_m, t_s)
            assert np.all(np.diff(found) > 0)  # ascending
            assert np.isin(truth, found).all()
            assert len(found) < 2000
