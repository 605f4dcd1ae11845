"""Executors of a sweep: serial (in this process, for debugging) or Dask (a LocalCluster or a scheduler).

    out_dir/
      sweep.resolved.toml     the sweep as run (loadable again) and its run ids
      runs/<run_id>/          one complete run folder per run (summary.json marks it complete)
      runs.parquet            one row per complete run: run_id, repetition, seed, grid keys, summary keys

Nothing is lost: complete run folders are skipped when the sweep runs again; incomplete ones (a
hidden temporary folder left by a killed run, or a folder without summary.json) are redone; a Dask
worker that dies mid-run has its run retried elsewhere. One SUMO per process: libsumo holds a
single instance per process, so Dask workers are single-threaded processes (and a lock keeps
runs apart on a multi-threaded worker of an existing cluster). Serial and Dask give the same table.
"""

import hashlib
import json
import os
import re
import shutil
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import pandas as pd

from desim.errors import ConfigError, DesimError
from desim.experiment.sweep import RunSpec, Sweep, expand, load_sweep, resolved_toml

TABLE_NAME = "runs.parquet"
RESOLVED_NAME = "sweep.resolved.toml"
RUNS_DIR = "runs"
TASK_RETRIES = 2
"""Extra attempts of a Dask task whose run raised or whose worker died."""
TABLE_EVERY_S = 2.0
"""The table is rewritten at most this often while a sweep runs (and always at the end)."""
NOT_IN_TABLE = ("wall_time_s", "real_time_factor")
"""Summary keys that vary between identical runs (compare tables without them)."""

_SUMO_LOCK = threading.Lock()  # libsumo: one SUMO per process, even on a multi-threaded worker


class SweepError(DesimError):
    """Some runs of a sweep failed; the others are complete and in the table (`table`)."""

    def __init__(self, message: str, failures: dict[str, str], table: pd.DataFrame):
        super().__init__(message)
        self.failures, self.table = failures, table


def run_sweep(
    sweep: Sweep | str | Path,
    out_dir: str | Path,
    executor: str = "serial",
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
) -> pd.DataFrame:
    """Run every incomplete run of the sweep into out_dir/runs/<run_id>; returns runs.parquet's table.

    executor "serial" runs here, one after another; "dask" starts a LocalCluster of `workers`
    single-threaded processes, or uses the cluster at `scheduler` (its workers must see out_dir).
    Raises ConfigError before any run if the sweep is bad, SweepError if some runs failed.
    """
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    _check_executor(executor, workers, scheduler)
    runs = expand(sweep)
    out_dir = Path(out_dir).resolve()
    runs_dir = out_dir / RUNS_DIR
    table = _open_table(sweep, runs, out_dir)
    todo = [spec for spec in runs if spec.run_id not in table.summaries]
    failures: dict[str, str] = {}
    with _Bar(sweep.name, len(runs), len(runs) - len(todo), progress) as bar:

        def finished(spec: RunSpec, summary: dict | None, error: str | None) -> None:
            if summary is not None:
                table.add(spec, summary)
            else:
                failures[spec.run_id] = error
            bar.advance(failed=len(failures))
            table.write(throttle=True)

        try:
            if todo and executor == "serial":
                _run_serial(todo, runs_dir, sweep.scenario, finished)
            elif todo:
                _run_dask(
                    todo,
                    runs_dir,
                    sweep.scenario,
                    finished,
                    workers=workers,
                    scheduler=scheduler,
                    out_dir=out_dir,
                )
        finally:
            table.write()
    result = table.read()
    if failures:
        raise _sweep_error(sweep, len(runs), failures, result, out_dir)
    return result


def _open_table(sweep: Sweep, runs: list[RunSpec], out_dir: Path) -> "_Table":
    """Prepare out_dir (runs/, sweep.resolved.toml); the table holds the runs already complete there."""
    runs_dir = out_dir / RUNS_DIR
    runs_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / RESOLVED_NAME).write_text(resolved_toml(sweep, runs))
    table = _Table(out_dir / TABLE_NAME, sweep)
    for spec in runs:
        summary = read_complete(runs_dir / spec.run_id)
        if summary is not None:
            table.add(spec, summary)
    return table


def _sweep_error(
    sweep: Sweep, n_runs: int, failures: dict[str, str], result: pd.DataFrame, out_dir: Path
) -> SweepError:
    first_id = next(iter(failures))
    return SweepError(
        f"sweep {sweep.name}: {len(failures)} of {n_runs} runs failed (first: {first_id}: "
        f"{failures[first_id]}); {len(result)} complete runs are in {out_dir / TABLE_NAME}; "
        "run the sweep again to retry the failed ones",
        failures,
        result,
    )


def _check_executor(executor: str, workers: int, scheduler: str | None) -> None:
    """ConfigError unless the executor is known and gets what it needs (workers, or a scheduler)."""
    if executor not in ("serial", "dask"):
        raise ConfigError(f"executor: expected 'serial' or 'dask', got {executor!r}")
    if executor == "serial" and scheduler:
        raise ConfigError("--scheduler: needs the dask executor (the serial executor runs here)")
    if executor == "dask" and not scheduler and not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"--workers: expected a whole number >= 1, got {workers!r}")


def read_complete(folder: Path) -> dict | None:
    """The summary of a complete run folder (it has summary.json), else None."""
    try:
        return json.loads((folder / "summary.json").read_text())
    except (FileNotFoundError, NotADirectoryError, json.JSONDecodeError):
        return None


def execute_run(task: dict) -> dict:
    """One run of a sweep (the Dask task; top level so that it pickles by name): its summary.

    A complete folder is kept as it is; a stale hidden temporary folder of the run (left by a
    process that died) is removed; a folder without summary.json is replaced once the run succeeds.
    """
    from desim.config import ScenarioConfig
    from desim.experiment.run import run_one
    from desim.experiment.sweep import run_id

    folder = Path(task["folder"])
    done = read_complete(folder)
    if done is not None:
        return done
    config = ScenarioConfig.model_validate(task["config"])
    if run_id(config, task["repetition"], Path(task["scenario"])) != folder.name:
        raise RuntimeError(
            f"run {folder.name}: the config changed on its way to this worker (desim version?)"
        )
    with _SUMO_LOCK:
        remove_stale_temporaries(folder)
        run_one(config, folder, overwrite=folder.exists())
    return json.loads((folder / "summary.json").read_text())


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Remove the hidden temporary folders of run_one for `folder` whose process is gone; returns them."""
    pattern = re.compile(rf"\.{re.escape(folder.name)}\.incomplete-(\d+)")
    removed = []
    for tmp in folder.parent.glob(f".{folder.name}.incomplete-*"):
        match = pattern.fullmatch(tmp.name)
        if match and int(match.group(1)) != os.getpid() and not _alive(int(match.group(1))):
            shutil.rmtree(tmp, ignore_errors=True)
            removed.append(tmp)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _task(spec: RunSpec, runs_dir: Path, scenario: Path) -> dict:
    return {
        "folder": str(runs_dir / spec.run_id),
        "config": spec.config.model_dump(),
        "repetition": spec.repetition,
        "scenario": str(scenario),
    }


Finished = Callable[[RunSpec, dict | None, str | None], None]


def _run_serial(todo: list[RunSpec], runs_dir: Path, scenario: Path, finished: Finished) -> None:
    for spec in todo:
        try:
            summary = execute_run(_task(spec, runs_dir, scenario))
        except Exception as exc:  # a failed run is reported; the others go on
            finished(spec, None, _one_line(exc))
        else:
            finished(spec, summary, None)


def _run_dask(
    todo: list[RunSpec],
    runs_dir: Path,
    scenario: Path,
    finished: Finished,
    *,
    workers: int,
    scheduler: str | None,
    out_dir: Path,
) -> None:
    import logging

    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.CRITICAL,  # a failed run is reported once, in SweepError
        )
        client = Client(cluster)
    salt = hashlib.blake2b(str(out_dir).encode(), digest_size=4).hexdigest()  # two sweeps, one scheduler
    try:
        futures = {}
        for spec in todo:
            future = client.submit(
                execute_run,
                _task(spec, runs_dir, scenario),
                key=f"desim-run-{spec.run_id}-{salt}",
                pure=False,
                retries=TASK_RETRIES,
            )
            futures[future.key] = (spec, future)
        try:
            for future in as_completed([f for _, f in futures.values()]):
                spec = futures[future.key][0]
                try:
                    summary = future.result()
                except Exception as exc:  # raised in every attempt, or the workers kept dying
                    finished(spec, None, _one_line(exc))
                else:
                    finished(spec, summary, None)
        finally:
            client.cancel([f for _, f in futures.values()])
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


class _Table:
    """runs.parquet: one row per complete run of the sweep, sorted by run id, rewritten atomically."""

    def __init__(self, path: Path, sweep: Sweep):
        self.path, self.grid_keys = path, list(sweep.grid)
        self.summaries: dict[str, tuple[RunSpec, dict]] = {}
        self._written_at = 0.0

    def add(self, spec: RunSpec, summary: dict) -> None:
        self.summaries[spec.run_id] = (spec, summary)

    def frame(self) -> pd.DataFrame:
        rows = [self._row(*self.summaries[rid]) for rid in sorted(self.summaries)]
        columns = ["run_id", "repetition", "seed", *self.grid_keys]
        frame = pd.DataFrame(rows, columns=_union(columns, rows))
        for column in frame.columns:
            frame[column] = _uniform(frame[column].tolist())
        return frame

    def _row(self, spec: RunSpec, summary: dict) -> dict:
        row = {"run_id": spec.run_id, "repetition": spec.repetition, "seed": spec.seed, **spec.point}
        for key, value in summary.items():
            row.setdefault(key, value)
        return row

    def write(self, throttle: bool = False) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        if throttle and time.monotonic() - self._written_at < TABLE_EVERY_S:
            return
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        pq.write_table(pa.Table.from_pandas(self.frame(), preserve_index=False), tmp)
        os.replace(tmp, self.path)
        self._written_at = time.monotonic()

    def read(self) -> pd.DataFrame:
        return pd.read_parquet(self.path)


def _union(columns: list[str], rows: Iterable[dict]) -> list[str]:
    seen = dict.fromkeys(columns)
    for row in rows:
        seen.update(dict.fromkeys(row))
    return list(seen)


def _kind(value: object) -> str | None:
    if value is None:
        return None
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int | float):
        return "number"
    if isinstance(value, str):
        return "str"
    return "json"


def _uniform(values: list) -> list:
    """A column of one kind; dicts, lists and mixed kinds become JSON text (None stays None)."""
    kinds = {_kind(v) for v in values} - {None}
    if len(kinds) <= 1 and "json" not in kinds:
        return values
    return [None if v is None else json.dumps(v, sort_keys=True, default=str) for v in values]


class _Bar:
    """A rich progress bar over the runs of a sweep (nothing when progress is off)."""

    def __init__(self, name: str, total: int, skipped: int, enabled: bool):
        self.name, self.total, self.skipped, self.enabled = name, total, skipped, enabled
        self._bar = self._task = None

    def __enter__(self):
        if self.enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[status]}"),
                TimeElapsedColumn(),
            )
            self._bar.__enter__()
            status = f"{self.skipped} already complete" if self.skipped else ""
            self._task = self._bar.add_task(
                f"sweep {self.name}", total=self.total, completed=self.skipped, status=status
            )
        return self

    def advance(self, failed: int) -> None:
        if self._bar is not None:
            parts = [f"{self.skipped} already complete"] if self.skipped else []
            parts += [f"{failed} failed"] if failed else []
            self._bar.update(self._task, advance=1, status=", ".join(parts))

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)
