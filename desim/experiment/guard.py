"""A run in a child process, so that a crash of SUMO itself is reported instead of killing desim silently.

libsumo runs SUMO inside the desim process: a segmentation fault in SUMO, or the kernel's out-of-memory
killer, ends the process with a signal and no Python code runs to say why. The console command `desim
run` therefore forks (POSIX only) and the parent, which holds no SUMO, turns a child's death by a signal
into one line naming the signal; the child's partial run folder stays where it is, so nothing written
so far is lost. In-process callers (tests, desim.api) do not fork.
"""

import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path

from desim.sumo.preflight import signal_name

NO_FORK_ENV = "DESIM_NO_FORK"
"""Set to run in the desim process itself (e.g. under a debugger)."""


def crash_message(number: int, partial: Path) -> str:
    """The one line for a run process that died of signal `number`; `partial` is its temporary folder."""
    cause = {
        signal.SIGKILL: "killed (SIGKILL: often the kernel's out-of-memory killer)",
        signal.SIGSEGV: "crashed inside SUMO (segmentation fault)",
        signal.SIGABRT: "aborted inside SUMO or a native library (SIGABRT)",
        signal.SIGBUS: "crashed inside SUMO (bus error)",
    }.get(number, f"ended by {signal_name(number)}")
    kept = f"; partial run folder kept: {partial}" if partial.exists() else ""
    return f"run: the run process {cause} ({signal_name(number)}){kept}"


def run_guarded(work: Callable[[], int], partial_of: Callable[[int], Path]) -> int:
    """Run work() in a forked child and return its exit status; if the child dies by a signal, print one
    line (crash_message; `partial_of(child pid)` is its temporary run folder) and return 128 + signal."""
    if not hasattr(os, "fork") or os.environ.get(NO_FORK_ENV):
        return work()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: do the work, never return into the caller's stack
        code = 1
        try:
            code = work()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    status = _wait(pid)
    if os.WIFSIGNALED(status):
        number = os.WTERMSIG(status)
        print(f"desim: error: {crash_message(number, partial_of(pid))}", file=sys.stderr)
        return 128 + number
    return os.WEXITSTATUS(status)


def _wait(pid: int) -> int:
    """The child's wait status; Ctrl-C reaches the child too (same process group), which reports it."""
    while True:
        try:
            return os.waitpid(pid, 0)[1]
        except KeyboardInterrupt:
            continue
