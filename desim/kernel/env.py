"""The SimPy kernel: clock, same-time priorities, RNG streams and an optional event trace."""

import gc
import heapq
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from enum import IntEnum

import simpy

from desim.kernel.rng import RngStreams

TIME_RESOLUTION_S = 1e-6
"""Scheduled times are rounded to 1 us, so k * 0.1 s and k/10 * 1 s are the same instant."""


YOUNG_COLLECTION_ALLOCATIONS = 10_000
"""Container allocations between two collections of the youngest generation while a run's events are
processed (Python's default is 700; our choice, measured: see collector_for_the_event_loop)."""


@contextmanager
def collector_for_the_event_loop() -> Iterator[None]:
    """Python's cyclic garbage collector set for an event loop, restored after: the objects that exist
    when it starts (modules, the assembled run) are frozen out of the collections, and the youngest
    generation is collected every YOUNG_COLLECTION_ALLOCATIONS allocations. A run makes millions of
    short-lived objects with hardly any cycles; with the defaults the collector took ~5 % of a dense
    200-vehicle run's CPU (0.34 s of 10 s simulated, most of it two full collections re-scanning the
    long-lived objects), tuned ~0.015 s. Only the young generations are collected before the freeze
    (2 ms): a full collection there took 0.07-0.11 s (~2 % of a 10-s dense run) to free ~30 k objects
    left from imports and assembly, which stay frozen until the loop ends instead (our choice).
    Process-wide (runs in threads of one process share it)."""
    thresholds = gc.get_threshold()
    gc.collect(1)
    gc.freeze()
    gc.set_threshold(YOUNG_COLLECTION_ALLOCATIONS, *thresholds[1:])
    try:
        yield
    finally:
        gc.set_threshold(*thresholds)
        gc.unfreeze()


class Priority(IntEnum):
    """Order of events at the same instant (DESIGN step 3): SUMO step, sensing, sending, deliveries."""

    SUMO_STEP = 0
    SENSE = 1
    SEND = 2
    DELIVER = 3
    NORMAL = 4


class EventIds:
    """SimPy's event id counter (`next()`), its value readable and settable: the channel engines
    (desim.net.engine) take ids from it for their own events, so ties in time and priority between theirs
    and the kernel's break in creation order, as among SimPy events."""

    __slots__ = ("value",)

    def __init__(self):
        self.value = 0

    def __next__(self) -> int:
        value = self.value
        self.value = value + 1
        return value


NO_EVENT = (float("inf"), 0, 0)


def quantize_s(t_s: float) -> float:
    """Round a time to the kernel's resolution (TIME_RESOLUTION_S)."""
    return round(t_s / TIME_RESOLUTION_S) * TIME_RESOLUTION_S


class TimedCalls:
    """Calls due at a time, kept outside SimPy (Kernel.call_at): an engine of the kernel (`head`,
    `advance`), so each runs where a SimPy event of the same (time, priority, id) would."""

    def __init__(self, kernel: "Kernel"):
        self.kernel = kernel
        self.heap: list[tuple] = []
        """(time, priority, event id, label, function, arguments), a heap."""
        self.head = NO_EVENT

    def push(self, t_s: float, priority: int, label: str, function: Callable, args: tuple) -> None:
        kernel = self.kernel
        item = (t_s, priority, next(kernel._eid), label, function, args)
        heapq.heappush(self.heap, item)
        if item[:3] < self.head:
            self.head = item[:3]

    def advance(self, until: tuple) -> None:
        """Run the first call (the kernel has found it before `until`)."""
        heap, kernel = self.heap, self.kernel
        t_s, priority, _, label, function, args = heapq.heappop(heap)
        self.head = heap[0][:3] if heap else NO_EVENT
        kernel._now = t_s
        if kernel.trace is not None:
            kernel.trace.append((t_s, priority, label))
        function(*args)


class Kernel(simpy.Environment):
    """SimPy environment of one run.

    `at(t_s, priority)` is the way to wait in desim: it schedules at an absolute, quantized time
    (never by accumulating dt) with a same-time priority. `call_at(t_s, priority, label, f, *args)`
    calls f(*args) then, where an event of `at` would run, without a SimPy event (a callback nothing
    waits on: deliveries to applications, 9 in 10 of a dense run's events; ~1.3 us instead of ~4.4 for
    an event scheduled and processed). With `trace=True` every processed event and call is kept in
    `trace` as (time_s, priority, label). `engines` (desim.net.engine.ChannelEngine and the timed calls)
    keep events of their own: before each SimPy event, theirs that come first are processed.
    """

    def __init__(self, seed: int, trace: bool = False):
        super().__init__(initial_time=0.0)
        self._eid = EventIds()
        self.rng = RngStreams(seed)
        self.trace: list[tuple[float, int, str]] | None = [] if trace else None
        self.calls = TimedCalls(self)
        self.engines: list = [self.calls]

    def at(self, t_s: float, priority: Priority = Priority.NORMAL, label: str = "") -> simpy.Event:
        """An event that fires at absolute time `t_s` (quantized) with the given priority."""
        delay_s = max(quantize_s(t_s) - self.now, 0.0)
        event = simpy.Event(self)
        event._ok = True
        event._value = None
        event.label = label
        self.schedule(event, int(priority), delay_s)
        return event

    def call_at(self, t_s: float, priority: Priority, label: str, function: Callable, *args) -> None:
        """function(*args) at absolute time `t_s` (quantized) with the given priority, in the order an
        event of `at(t_s, priority, label)` made now would have run."""
        now = self._now
        self.calls.push(now + max(quantize_s(t_s) - now, 0.0), int(priority), label, function, args)

    def step(self) -> None:
        """Process the next event (the engines' before it first), recording it first when tracing."""
        self._engines_before()
        if self.trace is not None and self._queue:
            t_s, priority, _, event = self._queue[0]
            self.trace.append((t_s, priority, getattr(event, "label", "") or type(event).__name__))
        super().step()

    def _engines_before(self) -> None:
        """Process the engines' events that come before the next SimPy event, in (time, priority, eid)
        order across engines; each call of an engine returns after a frame's end (Python code ran)."""
        engines = self.engines
        while True:
            queue = self._queue
            until = queue[0][:3] if queue else NO_EVENT
            first = engines[0]
            for other in engines[1:]:
                if other.head < first.head:
                    first = other
            if not first.head < until:
                return
            for other in engines:
                if other is not first and other.head < until:
                    until = other.head
            first.advance(until)
