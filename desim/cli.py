"""Command line: `desim run SCENARIO ...`, `desim validate SCENARIO ...`, `desim radio SCENARIO ...`,
`desim view RUN_DIR` and the rest (`desim --help`).

Every input error prints one line ("desim: error: <field or file>: <what is allowed>") and exits
with status 2, without a traceback.
"""

import argparse
import os
import sys
import traceback
from collections.abc import Iterable
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from desim.config import ScenarioConfig, load_scenario
from desim.errors import ConfigError, DesimError

TRACEBACK_ENV = "DESIM_TRACEBACK"
"""Set to print the traceback of an internal error (a bug) before its one line."""
SUMMARY_ROWS = (
    "scenario",
    "seed",
    "sim_time_s",
    "steps",
    "ended_by",
    "wall_time_s",
    "real_time_factor",
    "vehicles_total",
    "vehicles_av",
    "vehicles_connected",
    "vehicles_legacy",
    "vehicles_bad_sensor",
    "collisions",
)


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad command line in one line and exits with 2."""

    def error(self, message: str):
        raise ConfigError(f"{self.prog}: {message} (see {self.prog} --help)")


def _parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="desim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    _add_scenario_commands(sub)
    sweep = sub.add_parser(
        "sweep",
        help="run a grid of variants x repetitions (serial or on Dask)",
        description="run every incomplete run of a sweep; results join runs.parquet",
    )
    sweep.add_argument("sweep", help="sweep TOML (e.g. scenarios/studies/sweep_radio_power.toml)")
    sweep.add_argument("--out", type=Path, help="sweep folder (default: runs/<sweep name>)")
    sweep.add_argument(
        "--workers", type=_positive_int, default=2, help="local Dask worker processes (default 2)"
    )
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask cluster instead")
    sweep.add_argument("--serial", action="store_true", help="run here, one after another (debugging)")
    latency = sub.add_parser(
        "latency",
        help="latency budget of a BUDGET.toml or of a RUN_DIR's recorded hops",
        description="per-hop and per-path latency, share over the deadline, figures",
    )
    latency.add_argument(
        "target", help="a budget TOML (e.g. scenarios/studies/latency_thesis.toml) or a run folder"
    )
    latency.add_argument("--out", type=Path, help="output folder (default: runs/latency-<name>)")
    report = sub.add_parser(
        "report",
        help="report.md, report.html and figures of a run folder, a sweep folder or a folder of them",
        description="thesis Tables 2-4 side by side, interaction sensitivity, baseline, radio, latency",
    )
    report.add_argument("folder", type=Path, help="a run folder, a sweep folder, or a folder of them")
    report.add_argument("--out", type=Path, help="output folder (default: FOLDER itself)")
    view = sub.add_parser(
        "view",
        help="a self-contained HTML replay of a run folder (open it in a browser; no network needed)",
        description="road network, vehicles by role over time, messages and FN events, in one HTML file",
    )
    view.add_argument("run_dir", type=Path, help="a run folder")
    view.add_argument("--out", type=Path, help="HTML file (default: RUN_DIR/view.html)")
    return parser


def _add_scenario_commands(sub) -> None:
    """run, validate and radio: a scenario with overrides, seed and duration, and their own options."""
    for name, help_text in (
        ("run", "run a scenario and write a run folder"),
        ("validate", "check a scenario without running it"),
        ("radio", "reception probability, received power and airtimes of the scenario's radio models"),
    ):
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument(
            "scenario", help="scenario .toml, a SUMO .sumocfg, or a built-in name (lane_change/setting1)"
        )
        p.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a config value, e.g. --set roles.av_share=0.5 (repeatable)",
        )
        p.add_argument("--seed", type=_non_negative_int, help="run seed (default: simulation.seed)")
        p.add_argument("--duration", type=_positive_float, metavar="S", help="simulated seconds at most")
        if name == "radio":
            p.add_argument("--out", type=Path, help="output folder (default: runs/<scenario>-radio)")
            p.add_argument(
                "--max-distance",
                type=_positive_float,
                default=1500.0,
                metavar="M",
                help="largest distance of the curves in metres (default 1500)",
            )
        if name == "run":
            p.add_argument("--out", type=Path, help="run folder (default: runs/<scenario>-seed<N>)")
            p.add_argument(
                "--overwrite", action="store_true", help="replace --out if it exists (after success)"
            )
            p.add_argument("--quiet", action="store_true", help="no progress bar or summary table")


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if value < 0 or value >= 2**32:
        raise argparse.ArgumentTypeError(f"expected a whole number in [0, 2^32), got {text!r}")
    return value


def _positive_int(text: str) -> int:
    value = _non_negative_int(text)
    if value == 0:
        raise argparse.ArgumentTypeError("expected a whole number >= 1, got 0")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}")
    return value


def _load(args, console: Console) -> ScenarioConfig:
    """The scenario of run, validate or radio with --set, --seed and --duration; prints its notes."""
    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"simulation.seed={args.seed}")
    if args.duration is not None:
        overrides.append(f"simulation.duration_s={args.duration}")
    config, notes = load_scenario(args.scenario, overrides)
    for note in notes:
        console.print(f"note: {note}")
    return config


def _print_wrote(console: Console, paths: Iterable[Path]) -> None:
    console.print(f"wrote {', '.join(str(p) for p in paths)}")


def _default_out(config: ScenarioConfig) -> Path:
    base = Path("runs") / f"{config.scenario.name.replace('/', '-')}-seed{config.simulation.seed}"
    candidate, k = base, 2
    while candidate.exists():
        candidate, k = base.with_name(f"{base.name}-{k}"), k + 1
    return candidate


def _cmd_validate(args, console: Console) -> int:
    config = _load(args, console)
    demand = f", {config.demand.vehicles} vehicles" if config.demand else ", vehicles from the SUMO files"
    console.print(f"ok: {config.scenario.name} ({config.scenario.sumo_config}{demand})")
    return 0


def _cmd_run(args, console: Console) -> int:
    config = _load(args, console)
    out = Path(args.out if args.out is not None else _default_out(config)).resolve()
    if not args.guarded:
        return _run(args, console, config, out)
    from desim.experiment.guard import run_guarded
    from desim.experiment.run import temporary_folder

    return run_guarded(lambda: _guarded(args, console, config, out), lambda pid: temporary_folder(out, pid))


def _guarded(args, console: Console, config: ScenarioConfig, out: Path) -> int:
    """_run in the child process of run_guarded, with the one-line error handling of main."""
    try:
        return _run(args, console, config, out)
    except BaseException as exc:  # noqa: BLE001 (the child reports every failure as main does)
        return _report_failure(exc)


def _run(args, console: Console, config: ScenarioConfig, out: Path) -> int:
    from desim.experiment.run import run_one

    def note(text: str) -> None:
        console.print(f"note: {text}", highlight=False, soft_wrap=True)

    if args.quiet:
        summary = run_one(config, out, overwrite=args.overwrite, notes=note)
    else:
        columns = (
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("{task.fields[status]}"),
            TimeElapsedColumn(),
        )
        with Progress(*columns, console=console, transient=True) as bar:
            task = bar.add_task(f"{config.scenario.name}", total=config.simulation.duration_s, status="")

            def progress(t_s: float, n_vehicles: int) -> None:
                bar.update(task, completed=t_s, status=f"t={t_s:.0f} s, {n_vehicles} vehicles")

            summary = run_one(config, out, overwrite=args.overwrite, progress=progress, notes=note)
        table = Table(title=f"run folder: {Path(out).resolve()}", show_header=False)
        for key in SUMMARY_ROWS:
            table.add_row(key, str(summary.get(key)))
        console.print(table)
    if args.quiet:
        console.print(str(Path(out).resolve()))
    return 0


def _cmd_radio(args, console: Console) -> int:
    from analysis.radio_curves import write_radio_report

    config = _load(args, console)
    out = args.out or Path("runs") / f"{config.scenario.name.replace('/', '-')}-radio"
    report = write_radio_report(
        config.radio, out, max_distance_m=args.max_distance, seed=config.simulation.seed
    )
    table = Table(title=f"radio models of {config.scenario.name}")
    for column in ("channel", "method", "P < 0.9 beyond (m)", "P < 0.5 beyond (m)"):
        table.add_column(column)
    for kind in ("cch", "sch"):
        r = report[kind]
        table.add_row(
            r["label"].split(":")[0], r["method"], str(r["stays_below_0.9_m"]), str(r["stays_below_0.5_m"])
        )
    console.print(table)
    _print_wrote(console, report["paths"].values())
    return 0


def _cmd_sweep(args, console: Console) -> int:
    from desim.experiment.executors import run_sweep

    path = Path(args.sweep)
    if not path.is_file():
        raise ConfigError(f"sweep: file not found: {path}")
    out = args.out or Path("runs") / path.stem
    executor = "serial" if args.serial else "dask"
    table = run_sweep(path, out, executor=executor, workers=args.workers, scheduler=args.scheduler)
    console.print(f"{len(table)} runs in {Path(out).resolve() / 'runs.parquet'}")
    return 0


def _cmd_latency(args, console: Console) -> int:
    from analysis.latency import analyse, format_latency_table, load_budget, write_latency_report

    target = Path(args.target)
    if not target.exists():
        raise ConfigError(f"latency: no such budget file or run folder: {target}")
    result = analyse(load_budget(target))
    out = args.out or Path("runs") / f"latency-{target.stem or target.name}"
    paths = write_latency_report(result, out)
    console.print(format_latency_table(result), soft_wrap=True, highlight=False)
    _print_wrote(console, paths.values())
    return 0


def _cmd_report(args, console: Console) -> int:
    from analysis.report import write_report

    paths = write_report(args.folder, args.out)
    console.print(
        f"wrote {paths['md']}, {paths['html']} and {len(paths) - 2} figures", highlight=False, soft_wrap=True
    )
    return 0


def _cmd_view(args, console: Console) -> int:
    from analysis.replay import write_view

    path = write_view(args.run_dir, args.out)
    console.print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)", highlight=False, soft_wrap=True)
    return 0


def _report_failure(exc: BaseException) -> int:
    """Print the one line of a failure and return the exit status (DesimError 2, interrupt 130, else 1)."""
    if isinstance(exc, DesimError):
        print(f"desim: error: {exc}", file=sys.stderr)
        return exc.exit_code
    if isinstance(exc, KeyboardInterrupt):
        print("desim: interrupted; no run folder was written", file=sys.stderr)
        return 130
    if isinstance(exc, SystemExit):
        return exc.code if isinstance(exc.code, int) else 1
    if isinstance(exc, MemoryError):
        print("desim: error: out of memory (MemoryError); no run folder was written", file=sys.stderr)
        return 1
    if os.environ.get(TRACEBACK_ENV):
        traceback.print_exception(exc)
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" at {Path(where.filename).name}:{where.lineno}" if where else ""
    print(
        f"desim: error: internal error{at}: {type(exc).__name__}: {exc} "
        f"(set {TRACEBACK_ENV}=1 for the traceback)",
        file=sys.stderr,
    )
    return 1


def main(argv: list[str] | None = None) -> int:
    """The console command. Called with no argv (the `desim` script), `run` happens in a child process
    (desim.experiment.guard) so that a crash of SUMO is reported; with argv (tests), all in-process."""
    console = Console(stderr=False)
    try:
        args = _parser().parse_args(argv)
        args.guarded = argv is None
        commands = {
            "run": _cmd_run,
            "validate": _cmd_validate,
            "radio": _cmd_radio,
            "latency": _cmd_latency,
            "sweep": _cmd_sweep,
            "report": _cmd_report,
            "view": _cmd_view,
        }
        return commands[args.command](args, console)
    except (Exception, KeyboardInterrupt) as exc:  # noqa: BLE001 (every failure is one line)
        return _report_failure(exc)


if __name__ == "__main__":
    sys.exit(main())
