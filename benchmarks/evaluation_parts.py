"""The per-AV evaluation on the dense road, part by part: received objects, fusion, FN and case-c grading.

A dense 200-vehicle run (`--duration-s`, default 8 s) is made once with the parts' inputs recorded (a
World snapshot and the visibility answers for the graders); each part is then replayed on the recorded
inputs `--rounds` times and its fastest round reported in microseconds per evaluation, with a digest of
what it produced, so that a change to a part is timed in isolation (the dense road's evaluations are one
AV at a time: random superframe phases) and shown to keep its outputs (same digest before and after).

    .venv/bin/python benchmarks/evaluation_parts.py [--duration-s 8] [--rounds 15]
"""

import argparse
import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import desim.fusion.loop as loop
import desim.truth.fn_events as fn_events
from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.fusion.received import received_objects
from desim.recorder import Recorder
from desim.truth.case_c import CASE_C_SCHEMA, CaseCGrading
from desim.truth.fn_events import DETECTIONS_SCHEMA, GHOSTS_SCHEMA, HEALTH_SCHEMA, FnGrading

sys.path.insert(0, str(Path(__file__).parent))
from dense_road import SCENARIO, write_road  # noqa: E402


class _World:
    """The World columns the graders read, as they were at an evaluation."""

    def __init__(self, w):
        for name in ("x_m", "y_m", "heading_rad", "length_m", "width_m", "bad_sensor"):
            setattr(self, name, getattr(w, name).copy())
        self.ids = list(w.ids)
        self.n = len(self.ids)
        self.index = {v: i for i, v in enumerate(self.ids)}


class _Visibility:
    """The visibility answers an evaluation's grading asked for."""

    def __init__(self, visible, seen):
        self._visible, self._seen = visible, seen

    def visible(self, vehicle_id):
        return self._visible

    def seen_by(self, vehicle_id, t_s):
        return self._seen[(vehicle_id, t_s)]


def record(duration_s: float) -> dict:
    """Run the dense road, keeping each part's inputs."""
    calls = {"received": [], "fuse": [], "graders": []}
    meta = {}
    original_received, original_fuse = loop.received_objects, loop.CooperativeFusion._fuse
    original_put = fn_events.FnGrading.put

    def received(superframes, now_s, **kw):
        calls["received"].append((list(superframes), now_s, kw))
        return original_received(superframes, now_s, **kw)

    def fuse(self, *args):
        meta.update(cfg=self.cfg, range_m=self.range_m)
        calls["fuse"].append(args)
        return original_fuse(self, *args)

    def put(self, ev):
        vis = self.visibility
        seen = {(c.sender_id, c.t_s): vis.seen_by(c.sender_id, c.t_s) for c in ev.contributors}
        calls["graders"].append((ev, _World(self.world), _Visibility(vis.visible(ev.av), seen), self.range_m))
        return original_put(self, ev)

    loop.received_objects, loop.CooperativeFusion._fuse, fn_events.FnGrading.put = received, fuse, put
    try:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            overrides = [
                f"scenario.sumo_config='{write_road(tmp, 200)}'",
                f"simulation.duration_s={duration_s}",
            ]
            config, _ = load_scenario(SCENARIO / "dense_road.toml", overrides)
            run_one(config, tmp / "run")
    finally:
        loop.received_objects, loop.CooperativeFusion._fuse, fn_events.FnGrading.put = (
            original_received,
            original_fuse,
            original_put,
        )
    return {"calls": calls, "meta": meta}


def _replay_received(calls, digest):
    for superframes, now_s, kw in calls:
        r = received_objects(superframes, now_s, **kw)
        for name in ("xy_m", "vel_mps", "cov_m2", "sensor_xy_m", "itself"):
            digest.update(np.ascontiguousarray(getattr(r, name)).tobytes())


class _Evaluations:
    """An `outs` element: digests every Evaluation fusion hands on."""

    def __init__(self, digest):
        self.digest = digest

    def put(self, ev):
        d = ev.decisions
        for a in (ev.final_xy_m, ev.final_cov_m2, ev.fused_xy_m, d.code, d.mean, d.var, d.score):
            self.digest.update(np.ascontiguousarray(a).tobytes())
        self.digest.update(ev.association.group_of_other.tobytes())


def _replay_fuse(calls, meta, digest):
    fusion = loop.CooperativeFusion(
        meta["cfg"], kernel=None, world=None, local_maps=None, range_m=meta["range_m"], q_m2ps3=0.0,
        outs=(_Evaluations(digest),),
    )  # fmt: skip
    for args in calls:
        fusion._fuse(*args)


def _replay_graders(calls, digest, which):
    recorder = Recorder()
    tables = [
        recorder.table(n, s)
        for n, s in (("d", DETECTIONS_SCHEMA), ("h", HEALTH_SCHEMA), ("g", GHOSTS_SCHEMA))
    ]
    fn = FnGrading(
        world=None, visibility=None, range_m=0.0, detections=tables[0], health=tables[1], ghosts=tables[2]
    )
    case_c = CaseCGrading(None, recorder.table("c", CASE_C_SCHEMA))
    for ev, world, visibility, range_m in calls:
        if which == "fn":
            fn.world, fn.visibility, fn.range_m = world, visibility, range_m
            fn.put(ev)
        else:
            case_c.world = world
            case_c.put(ev)
    return lambda: (
        [repr(fn.summary() if which == "fn" else case_c.summary())]
        + [repr(table.to_arrow().to_pylist()) for table in recorder.tables.values()]
    )


def time_part(replay, n_calls: int, rounds: int) -> dict[str, object]:
    """Fastest of `rounds` replays in us per call, and the digest of one replay's outputs (a replay feeds
    a digest as it goes, or returns what to digest after it: tables are read outside the timing)."""
    digest = hashlib.sha256()
    after = replay(digest)
    for text in after() if after else ():
        digest.update(text.encode())
    best_s = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        replay(hashlib.sha256())
        best_s = min(best_s, time.perf_counter() - start)
    return {"us_per_evaluation": round(best_s / max(n_calls, 1) * 1e6, 1), "digest": digest.hexdigest()[:16]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=8.0)
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args()
    recorded = record(args.duration_s)
    calls, meta = recorded["calls"], recorded["meta"]
    parts = {
        "received_objects": (lambda d: _replay_received(calls["received"], d), len(calls["received"])),
        "fusion": (lambda d: _replay_fuse(calls["fuse"], meta, d), len(calls["fuse"])),
        "fn_grading": (lambda d: _replay_graders(calls["graders"], d, "fn"), len(calls["graders"])),
        "case_c_grading": (lambda d: _replay_graders(calls["graders"], d, "case_c"), len(calls["graders"])),
    }
    result = {"evaluations": len(calls["fuse"])}
    result |= {name: time_part(replay, n, args.rounds) for name, (replay, n) in parts.items()}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
