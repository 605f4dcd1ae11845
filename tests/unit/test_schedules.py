import numpy as np

from desim.kernel import Kernel, Priority
from desim.roles import Role
from desim.schedules import PHASE_RESOLUTION_S, PeriodicSchedule
from desim.world import World
from tests.unit.test_world import states


def world_with(ids_roles_phases):
    w = World()
    w.add_static_column("phase.bsm", np.float64, 0.0)
    for vid, role, phase in ids_roles_phases:
        w.depart(vid, length_m=4.0, role=int(role), **{"phase.bsm": phase})
    n = len(ids_roles_phases)
    w.update(states(0.0, [v for v, _, _ in ids_roles_phases], np.zeros((n, 2)), [90] * n, [0] * n, [0] * n))
    return w


def test_aligned_schedule_fires_every_period_with_member_rows_only():
    k = Kernel(1)
    w = world_with([("a", Role.AV, 0.0), ("b", Role.LEGACY, 0.0), ("c", Role.AV, 0.0)])
    sched = PeriodicSchedule(k, w, "sensing", 0.1, Priority.SENSE, lambda w: w.rows_with_role(Role.AV))
    calls = []
    sched.subscribe(lambda t, rows: calls.append((round(t, 6), rows.tolist())))
    k.run(until=0.45)
    assert calls == [(0.0, [0, 2]), (0.1, [0, 2]), (0.2, [0, 2]), (0.3, [0, 2]), (0.4, [0, 2])]


def test_phased_schedule_serves_each_vehicle_at_its_phase_once_per_period():
    k = Kernel(1)
    w = world_with([("a", Role.AV, 0.013), ("b", Role.CONNECTED, 0.05), ("c", Role.AV, 0.013)])
    sched = PeriodicSchedule(k, w, "bsm", 0.1, Priority.SEND, lambda w: np.ones(w.n, bool), phased=True)
    calls = []
    sched.subscribe(lambda t, rows: calls.append((round(t, 6), rows.tolist())))
    k.run(until=0.2)
    assert calls == [(0.013, [0, 2]), (0.05, [1]), (0.113, [0, 2]), (0.15, [1])]


def test_schedule_runs_after_the_sumo_step_of_the_same_instant():
    k = Kernel(1)
    w = world_with([("a", Role.AV, 0.0)])
    order = []

    def sumo():
        for i in range(1, 3):
            yield k.at(i * 0.1, Priority.SUMO_STEP)
            order.append(("sumo", round(k.now, 6)))

    k.process(sumo())
    sched = PeriodicSchedule(k, w, "sensing", 0.1, Priority.SENSE, lambda w: np.ones(w.n, bool))
    sched.subscribe(lambda t, rows: order.append(("sense", round(t, 6))))
    k.run(until=0.25)
    assert order == [("sense", 0.0), ("sumo", 0.1), ("sense", 0.1), ("sumo", 0.2), ("sense", 0.2)]


def test_phases_are_reproducible_quantized_and_within_the_period():
    w = World()
    a = PeriodicSchedule(Kernel(5), w, "bsm", 0.1, Priority.SEND, lambda w: np.ones(w.n, bool), phased=True)
    b = PeriodicSchedule(
        Kernel(5), World(), "bsm", 0.1, Priority.SEND, lambda w: np.ones(w.n, bool), phased=True
    )
    phases = [a.draw_phase_s(f"v{i}") for i in range(200)]
    assert phases == [b.draw_phase_s(f"v{i}") for i in range(200)]
    assert all(0.0 <= p < 0.1 for p in phases)
    assert all(abs(p / PHASE_RESOLUTION_S - round(p / PHASE_RESOLUTION_S)) < 1e-9 for p in phases)
    assert len(set(phases)) > 50  # spread over the 100 slots


def test_no_process_until_something_subscribes():
    k = Kernel(1, trace=True)
    sched = PeriodicSchedule(k, World(), "superframe", 1.0, Priority.SEND, lambda w: np.ones(w.n, bool))
    k.run(until=5.0)
    assert not any(label == "superframe" for _, _, label in k.trace)
    sched.subscribe(lambda t, rows: None)
    k.run(until=7.5)
    assert [t for t, _, label in k.trace if label == "superframe"] == [5.0, 6.0, 7.0]


def test_a_vehicle_departing_after_its_phase_first_sends_in_the_next_period():
    # period 1 s; "a" at phase 0.5; "b" (phase 0.2) and "c" (phase 0.7) depart at 0.3 s, while the
    # schedule waits for 0.5: "c" sends at 0.7 this period, "b" first at 1.2 (never late, at 0.5)
    k = Kernel(1)
    w = world_with([("a", Role.AV, 0.5)])
    sched = PeriodicSchedule(k, w, "bsm", 1.0, Priority.SEND, lambda w: np.ones(w.n, bool), phased=True)
    calls = []
    sched.subscribe(lambda t, rows: calls.append((round(t, 6), [w.ids[r] for r in rows])))

    def arrive(_e):
        w.depart("b", length_m=4.0, role=int(Role.AV), **{"phase.bsm": 0.2})
        w.depart("c", length_m=4.0, role=int(Role.AV), **{"phase.bsm": 0.7})
        w.update(states(0.3, ["a", "b", "c"], np.zeros((3, 2)), [90] * 3, [0] * 3, [0] * 3))

    k.at(0.3, Priority.SUMO_STEP).callbacks.append(arrive)
    k.run(until=1.8)
    assert calls == [(0.5, ["a"]), (0.7, ["c"]), (1.2, ["b"]), (1.5, ["a"]), (1.7, ["c"])]
