"""LIDAR scan: `desim.perception.lidar.scan` (culled) against a naive numpy scan without culling.

Scene: a 3-lane highway stretch of 3 km (lanes 3.2 m apart), 200 vehicles at random positions
along it (overlaps allowed), 100 of them carrying a sensor (thesis 4.1: 720 beams, 120 m). The
naive version tests every sensor x beam x box, one sensor at a time (the fastest chunk size
here). Both run in this process on the same scene and must agree. They are timed in alternation,
--repeats times (the culled scan as the mean of 20 calls); reports the best of each, their
ratio and sensor scans per second.

    .venv/bin/python benchmarks/lidar_scan.py [--sensors 100] [--vehicles 200] [--repeats 5]
"""

import argparse
import time

import numpy as np

from desim.perception.lidar import BEAMS, MAX_RANGE_M, scan


def highway(rng: np.random.Generator, vehicles: int, length_m: float = 3000.0, lanes: int = 3):
    """Centres, headings, lengths and widths of vehicles on a straight multi-lane road."""
    lane = rng.integers(0, lanes, vehicles)
    centers = np.column_stack((rng.uniform(0, length_m, vehicles), 3.2 * lane + rng.normal(0, 0.2, vehicles)))
    lengths = rng.choice([4.5, 5.0, 7.1, 12.0], vehicles)
    return centers, rng.normal(0, 0.02, vehicles), lengths, np.where(lengths > 7, 2.5, 1.8)


def naive_scan(origins, headings, centers, box_h, lengths, widths, *, self_index):
    """Every (sensor, beam, box) by the slab method, one sensor (beams x boxes) at a time; no culling."""
    out = np.empty((len(origins), BEAMS))
    cb, sb = np.cos(box_h), np.sin(box_h)
    hl, hw = lengths / 2, widths / 2
    for i, (o, h) in enumerate(zip(origins, headings, strict=True)):
        a = h + np.arange(BEAMS)[:, None] * (2 * np.pi / BEAMS)
        dx, dy = np.cos(a), np.sin(a)
        rx, ry = o[0] - centers[:, 0], o[1] - centers[:, 1]
        ox, oy = rx * cb + ry * sb, -rx * sb + ry * cb
        with np.errstate(divide="ignore", invalid="ignore"):
            ix, iy = 1.0 / (dx * cb + dy * sb), 1.0 / (-dx * sb + dy * cb)
            tx1, tx2 = (-hl - ox) * ix, (hl - ox) * ix
            ty1, ty2 = (-hw - oy) * iy, (hw - oy) * iy
            near = np.maximum(np.minimum(tx1, tx2), np.minimum(ty1, ty2))
            far = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
        t = np.where((near <= far) & (far >= 0), np.where(near >= 0, near, far), np.inf)
        t[:, self_index[i]] = np.inf
        best = t.min(axis=1)
        out[i] = np.where(best <= MAX_RANGE_M, best, np.inf)
    return out


def alternating_best_s(culled, naive, repeats: int, culled_calls: int = 20):
    """Best seconds per call of each, timed in alternation so drift on the machine affects both."""
    best_culled = best_naive = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(culled_calls):
            culled()
        best_culled = min(best_culled, (time.perf_counter() - start) / culled_calls)
        start = time.perf_counter()
        naive()
        best_naive = min(best_naive, time.perf_counter() - start)
    return best_culled, best_naive


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sensors", type=int, default=100)
    parser.add_argument("--vehicles", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    centers, box_h, lengths, widths = highway(rng, args.vehicles)
    own = rng.choice(args.vehicles, args.sensors, replace=False)
    scene = (centers[own], box_h[own], centers, box_h, lengths, widths)

    culled, naive = scan(*scene, self_index=own), naive_scan(*scene, self_index=own)
    culled_s, naive_s = alternating_best_s(
        lambda: scan(*scene, self_index=own), lambda: naive_scan(*scene, self_index=own), args.repeats
    )
    finite = np.isfinite(naive)
    if not (
        np.array_equal(np.isfinite(culled), finite) and np.allclose(culled[finite], naive[finite], atol=1e-9)
    ):
        raise SystemExit("culled and naive scans differ")
    print(f"{args.sensors} sensors x {BEAMS} beams among {args.vehicles} vehicles (3 lanes, 3 km)")
    print(f"hits per scan: {finite.sum() / args.sensors:.1f} beams")
    print(f"culled scan: {culled_s * 1e3:8.2f} ms per call, {args.sensors / culled_s:9.0f} sensor scans/s")
    print(f"naive scan:  {naive_s * 1e3:8.2f} ms per call, {args.sensors / naive_s:9.0f} sensor scans/s")
    print(f"ratio naive / culled: {naive_s / culled_s:.1f}")


if __name__ == "__main__":
    main()
