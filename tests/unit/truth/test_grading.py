"""Grading against truth on hand-built scenes: one-to-one gated assignment, local misses, verdicts, ghosts."""

import numpy as np
import pytest

from desim.fusion.association import Association
from desim.fusion.decisions import Decision, Decisions
from desim.fusion.records import Contributor, Evaluation
from desim.geometry import box_distance_m
from desim.perception.records import LidarFrame
from desim.perception.tracking import Gaussians
from desim.recorder import Table
from desim.truth.fn_events import DETECTIONS_SCHEMA, GHOSTS_SCHEMA, HEALTH_SCHEMA, FnGrading
from desim.truth.grading import TOLERANCE_M, Neighbours, assign
from desim.truth.visibility import Visibility
from desim.world import VehicleStates, World

LENGTH_M, WIDTH_M = 5.0, 1.8  # the passenger vType (scenarios/vtypes.add.xml)
LANE_M = 3.2  # SUMO's default lane width (the scenarios' networks set none)
T_S = 10.0
RANGE_M = 120.0  # perception.max_range_m
# ego (bad sensor) at the origin heading east; "a" and "b" side by side 20 m ahead on adjacent lanes;
# "c", an AV 130 m ahead (beyond the ego's range, within range of "a" and "b"), shares its view
CENTRES = {"ego": (0.0, 0.0), "a": (20.0, 0.0), "b": (20.0, LANE_M), "c": (130.0, 0.0)}
A_EDGE_Y, B_EDGE_Y = WIDTH_M / 2, LANE_M - WIDTH_M / 2  # a's left side, b's right side: 1.4 m apart


def world() -> World:
    w = World()
    for vid in CENTRES:
        w.depart(vid, length_m=LENGTH_M, width_m=WIDTH_M, bad_sensor=vid == "ego")
    front = np.array([(x + LENGTH_M / 2, y) for x, y in CENTRES.values()])
    n = len(CENTRES)
    zeros = np.zeros(n)
    w.update(
        VehicleStates(T_S, list(CENTRES), front, np.full(n, 90.0), zeros, zeros, zeros, ["e_0"] * n, zeros)
    )
    return w


def boxes(w: World, ids: list[str]):
    rows = [w.index[v] for v in ids]
    return np.column_stack((w.x_m, w.y_m))[rows], w.heading_rad[rows], w.length_m[rows], w.width_m[rows]


def gaussians(xy) -> Gaussians:
    xy = np.array(xy, float).reshape(-1, 2)
    n = len(xy)
    none = np.zeros((n, 2, 2))
    return Gaussians(
        xy, np.tile(0.25 * np.eye(2), (n, 1, 1)), np.zeros((n, 2)), np.arange(n), np.zeros(n), none, none
    )


def grade(local_xy, fused_only_xy, seen_by_c: list[str]) -> tuple[FnGrading, Table]:
    """The ego's evaluation at T_S: its local map kept as it is, the fused-only objects accepted (case a);
    "c"'s superframe of T_S contributes, its LIDAR having hit `seen_by_c`."""
    w = world()
    visibility = Visibility(w, keep_s=2.0)
    hit = np.array([[w.index[v] for v in seen_by_c] or [-1]])
    visibility.put(LidarFrame(["c"], np.full(hit.shape, 10.0), hit, list(w.ids)))
    visibility.on_superframe_instant(T_S, np.array([w.index["c"]]))
    local, fused = gaussians(local_xy), gaussians(fused_only_xy)
    n_local, n_fused = len(local.xy_m), len(fused.xy_m)
    code = np.array([Decision.LOCAL_ONLY] * n_local + [Decision.FUSED_ONLY] * n_fused)
    nan = np.full(len(code), np.nan)
    evaluation = Evaluation(
        t_s=T_S,
        av="ego",
        row=w.index["ego"],
        own_xy_m=np.array(CENTRES["ego"]),
        local=local,
        association=Association(n_local, np.arange(n_local, n_local + n_fused), n_local + n_fused),
        decisions=Decisions(code, nan, nan, nan, np.full(len(code), np.inf), nan),
        final_xy_m=np.concatenate((local.xy_m, fused.xy_m)),
        final_cov_m2=np.concatenate((local.cov_m2, fused.cov_m2)),
        fused_xy_m=np.concatenate((np.full((n_local, 2), np.nan), fused.xy_m)),
        contributors=(Contributor("c", T_S, CENTRES["c"]),),
        interaction_size=1 if n_fused else 0,
    )
    detections = Table("detections", DETECTIONS_SCHEMA)
    grading = FnGrading(
        world=w,
        visibility=visibility,
        range_m=RANGE_M,
        detections=detections,
        health=Table("h", HEALTH_SCHEMA),
        ghosts=Table("ghosts", GHOSTS_SCHEMA),
    )
    grading.put(evaluation)
    return grading, detections


def rows(detections: Table) -> list[dict]:
    return detections.to_arrow().to_pylist()


def test_the_neighbours_estimate_does_not_count_for_a_missed_vehicle():
    w = world()
    on_b = (20.0, B_EDGE_Y)  # a centroid on b's right side, 1.4 m from a's box
    distance = box_distance_m(np.array([on_b]), *boxes(w, ["a", "b"]))
    assert (
        distance[0].tolist() == pytest.approx([1.4, 0.0]) and distance[0, 0] <= TOLERANCE_M
    )  # within the gate of "a"
    got = assign(distance, np.array([0.5]))
    assert got.estimate.tolist() == [-1, 0] and got.assigned.tolist() == [True]
    assert got.distance_m[0] == np.inf and np.isnan(got.sigma_m[0])
    # through the grading: "a" is a local miss ("c" saw it), "b" is not; nothing corrects "a": failed
    grading, detections = grade([on_b], [], ["a"])
    (row,) = rows(detections)
    assert (row["target"], row["kind"], row["verdict"]) == ("a", "missed", "failed")
    assert row["local_error_m"] == pytest.approx(1.4) and row["bad_sensor"]  # the nearest, gone to "b"
    assert grading.summary()["fn_events"] == 1 and grading.summary()["fn_failed"] == 1


def test_one_estimate_near_two_vehicles_goes_to_one_of_them():
    w = world()
    gap = (20.0, LANE_M / 2)  # 0.7 m from both boxes
    got = assign(box_distance_m(np.array([gap]), *boxes(w, ["a", "b"])), np.array([0.5]))
    assert (got.estimate >= 0).sum() == 1 and got.assigned.tolist() == [True]
    # a second estimate only "a" can take: "a" takes it and the gap one goes to "b" (not both to "a")
    inside_a = (20.0, 0.0)
    got = assign(box_distance_m(np.array([gap, inside_a]), *boxes(w, ["a", "b"])), np.array([0.5, 0.5]))
    assert got.estimate.tolist() == [1, 0] and got.distance_m.tolist() == pytest.approx([0.0, 0.7])


def test_pairs_beyond_the_gate_are_never_assigned():
    w = world()
    far = (20.0, -0.9 - TOLERANCE_M - 0.1)  # right of "a", 1.6 m from its box
    got = assign(box_distance_m(np.array([far, (40.0, 0.0)]), *boxes(w, ["a"])), np.array([0.5, 0.5]))
    assert got.estimate.tolist() == [-1] and got.assigned.tolist() == [False, False]
    empty = assign(np.zeros((0, 2)), np.zeros(0))
    assert empty.estimate.tolist() == [-1, -1] and empty.assigned.tolist() == []


def test_two_estimates_inside_one_box_the_first_is_assigned():
    w = world()
    got = assign(box_distance_m(np.array([(19.0, 0.0), (21.0, 0.0)]), *boxes(w, ["a"])), np.array([3.0, 0.5]))
    assert got.estimate.tolist() == [0] and got.sigma_m.tolist() == [3.0]  # map order, deterministically


def test_a_ghost_in_the_gap_between_two_tracked_neighbours_is_counted():
    tracked = [(20.0, A_EDGE_Y), (20.0, B_EDGE_Y)]
    grading, detections = grade(tracked, [(20.0, LANE_M / 2)], ["a", "b"])
    s = grading.summary()
    assert s["ghosts"] == 1 and s["ghosts_near_vehicle"] == 1 and s["overestimate_pct"] == 100.0
    assert rows(detections) == []
    # a duplicate 0.3 m ahead of a tracked vehicle, a point with no vehicle near: two ghosts, one near "a"
    grading, _ = grade(tracked, [(22.8, 0.0), (60.0, 0.0)], ["a", "b"])
    assert (grading.summary()["ghosts"], grading.summary()["ghosts_near_vehicle"]) == (2, 1)
    ghosts = rows(grading.ghosts)  # the `ghosts` table: where each was put, for the replay
    assert [(g["x_m"], g["y_m"], g["near_vehicle"]) for g in ghosts] == [
        (22.8, 0.0, True),
        (60.0, 0.0, False),
    ]
    assert ghosts[0]["nearest_m"] == pytest.approx(0.3) and ghosts[1]["nearest_m"] > TOLERANCE_M
    # accepted where a vehicle has no other estimate: that vehicle takes it, no ghost
    grading, _ = grade(tracked[:1], [(20.0, LANE_M / 2)], ["a", "b"])
    assert grading.summary()["ghosts"] == 0 and grading.summary()["fn_passed"] == 1


def test_a_passed_and_a_failed_fn_event_of_a_bad_sensor_av():
    grading, detections = grade([], [(20.0, A_EDGE_Y - 0.3)], ["a", "b"])  # only "a" is restored
    got = {r["target"]: r for r in rows(detections)}
    assert sorted(got) == ["a", "b"] and all(
        r["kind"] == "missed" and r["seen_by_avs"] == 1 for r in got.values()
    )
    assert (got["a"]["verdict"], got["a"]["decision"]) == ("passed", "fused_only")
    assert got["a"]["final_error_m"] == 0.0 and got["a"]["final_sigma_m"] == pytest.approx(0.5)
    # "b"'s row names the nearest final estimate, which went to "a"
    assert (got["b"]["verdict"], got["b"]["decision"]) == ("failed", "fused_only")
    assert got["b"]["final_error_m"] == pytest.approx(1.7)
    s = grading.summary()
    assert (s["fn_events"], s["fn_passed"], s["fn_failed"], s["success_pct"]) == (2, 1, 1, 50.0)
    assert (s["fn_events_bad_sensor"], s["fn_passed_bad_sensor"], s["success_bad_sensor_pct"]) == (2, 1, 50.0)
    assert s["ghosts"] == 0 and s["overestimate_pct"] == 0.0 and s["fusion_evaluations"] == 1


def test_a_local_miss_is_an_fn_event_only_when_another_av_saw_the_vehicle():
    grading, detections = grade([], [], ["a"])  # "c"'s LIDAR hit "a", not "b"
    got = {r["target"]: r["seen_by_avs"] for r in rows(detections)}
    assert got == {"a": 1, "b": 0}  # both are local misses, recorded
    assert all(r["covering_avs"] == 1 for r in rows(detections))  # "c" is within range of both
    s = grading.summary()
    assert (s["fn_events"], s["fn_events_all"], s["fn_passed_all"]) == (1, 2, 0)
    assert s["success_pct"] == 0.0 and s["interaction_sensitivity"] == {"0": 0.0, "1": 0.0}
    assert s["fn_events_bad_sensor"] == 1 and s["ghosts"] == 0 and s["overestimate_pct"] is None


@pytest.mark.parametrize("seed", range(5))
def test_neighbours_leave_out_only_vehicles_beyond_every_points_gate(seed):
    """Random roads of 300 vehicles of the four classes' sizes and any heading: every vehicle Neighbours
    leaves out is farther than clear_m (> the gate) from every point (brute force over all boxes), and every
    vehicle within range is kept."""
    rng = np.random.default_rng(seed)
    w, n = World(), 300
    sizes = rng.choice([(5.0, 1.8), (6.5, 2.16), (7.1, 2.4), (12.0, 2.5)], n)
    ids = [f"v{i}" for i in range(n)]
    for vid, (length, width) in zip(ids, sizes, strict=True):
        w.depart(vid, length_m=length, width_m=width)
    xy = np.column_stack((rng.uniform(0, 3000, n), rng.uniform(-20, 20, n)))
    zeros = np.zeros(n)
    w.update(VehicleStates(T_S, ids, xy, rng.uniform(0, 360, n), zeros, zeros, zeros, ["e_0"] * n, zeros))
    row = int(rng.integers(n))
    own = np.array([w.x_m[row], w.y_m[row]])
    points = own + rng.normal(0.0, 60.0, (40, 2))
    nb = Neighbours.of(w, row, own, points, RANGE_M)
    assert nb.clear_m > TOLERANCE_M and row not in nb.rows
    out = np.setdiff1d(np.flatnonzero(np.arange(n) != row), nb.rows)
    assert len(out) > 200  # most of the road is left out
    centres = np.column_stack((w.x_m, w.y_m))
    d = box_distance_m(points, centres[out], w.heading_rad[out], w.length_m[out], w.width_m[out])
    assert d.min() > nb.clear_m
    within = np.flatnonzero(np.hypot(*(centres - own).T) <= RANGE_M)
    assert set(within) - {row} <= set(nb.rows.tolist())


def test_neighbours_of_a_point_not_finite_are_every_other_vehicle():
    w = world()
    nb = Neighbours.of(w, 0, np.zeros(2), np.array([[1.0, 0.0], [np.nan, 0.0]]), RANGE_M)
    assert nb.rows.tolist() == [1, 2, 3] and nb.clear_m == np.inf
