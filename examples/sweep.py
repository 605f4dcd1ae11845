"""A sweep from Python: BSM rate x AV share on lane-change setting 1, 2 repetitions, and its table.

    python examples/sweep.py             # from the project root; runs into runs/sweep_example/

Complete runs are kept: run it again and only the missing runs are simulated.
"""

import desim


def main() -> None:
    table = desim.sweep(
        "lane_change/setting1",
        grid={"schedules.bsm_hz": [10, 5], "roles.av_share": [0.25, 0.5]},
        repetitions=2,
        set={"simulation.duration_s": 30},
        out="runs/sweep_example",
    )
    columns = ["schedules.bsm_hz", "roles.av_share", "pdr_cch", "cbr_cch_mean", "fn_events"]
    print(table.groupby(columns[:2])[columns[2:]].mean())


if __name__ == "__main__":
    main()
