from desim.kernel import Kernel, Priority, quantize_s


def test_same_instant_runs_in_priority_order_whatever_the_scheduling_order():
    k = Kernel(seed=1)
    order = []

    def waiter(priority):
        yield k.at(1.0, priority)
        order.append(priority)

    for p in (Priority.DELIVER, Priority.SEND, Priority.SUMO_STEP, Priority.SENSE):
        k.process(waiter(p))
    k.run()
    assert order == [Priority.SUMO_STEP, Priority.SENSE, Priority.SEND, Priority.DELIVER]


def test_absolute_times_are_quantized_so_different_grids_meet():
    assert 3 * 0.1 != 0.25 + 0.05  # the float trap: 0.30000000000000004 vs 0.3
    assert quantize_s(3 * 0.1) == quantize_s(0.25 + 0.05)
    k = Kernel(seed=1)
    seen = []

    def stepper():
        for i in range(1, 4):
            yield k.at(i * 0.1, Priority.SUMO_STEP)
        seen.append(("step", k.now))

    def delivery():
        yield k.at(0.25 + 0.05, Priority.DELIVER)
        seen.append(("deliver", k.now))

    k.process(delivery())
    k.process(stepper())
    k.run()
    assert seen == [("step", 0.3), ("deliver", 0.3)]


def test_trace_records_processed_events_with_labels():
    k = Kernel(seed=1, trace=True)

    def proc():
        yield k.at(0.5, Priority.SEND, "bsm")

    k.process(proc())
    k.run()
    assert (0.5, int(Priority.SEND), "bsm") in k.trace


def _timed_scenario(k: Kernel, schedule) -> list[tuple[str, float]]:
    """Calls made by calls and by a process, at one instant and later, through `schedule(t, priority,
    label, f, *args)`; the order they ran in."""
    order = []

    def note(name):
        order.append((name, k.now))

    def chain():
        schedule(1.0, Priority.SEND, "c.inner", note, "made by a call")
        schedule(0.5, Priority.NORMAL, "c.past", note, "made for the past: runs now")

    def process():
        yield k.at(1.0, Priority.SENSE, "p.sense")
        note("process, SENSE")
        schedule(1.0, Priority.DELIVER, "c.from_process", note, "made by a process")
        yield k.at(1.0, Priority.DELIVER, "p.deliver")
        note("process, DELIVER")

    schedule(1.0, Priority.DELIVER, "c.first", note, "first DELIVER")
    k.process(process())
    schedule(1.0, Priority.SUMO_STEP, "c.step", chain)
    schedule(2.0, Priority.NORMAL, "c.last", note, "after every event")
    schedule(1.0, Priority.DELIVER, "c.second", note, "second DELIVER")
    k.run()
    return order


def test_timed_calls_run_where_events_made_at_the_same_moment_would():
    """call_at against a SimPy event of at() made at the same moment: the same order (same-time
    priorities, creation order among equals, calls made by calls and by processes, a time in the past,
    after the last event) and the same trace."""

    def with_events(k):
        def schedule(t_s, priority, label, function, *args):
            k.at(t_s, priority, label).callbacks.append(lambda _event: function(*args))

        return schedule

    for trace in (False, True):
        by_calls, by_events = Kernel(seed=1, trace=trace), Kernel(seed=1, trace=trace)
        order = _timed_scenario(by_calls, by_calls.call_at)
        assert order == _timed_scenario(by_events, with_events(by_events))
        assert len(order) == 8 and order[-1] == ("after every event", 2.0)
        assert by_calls.trace == by_events.trace


def test_no_trace_by_default():
    assert Kernel(seed=1).trace is None


def test_the_collector_is_set_for_the_event_loop_and_restored_after():
    import gc

    from desim.kernel.env import YOUNG_COLLECTION_ALLOCATIONS, collector_for_the_event_loop

    before = gc.get_threshold()
    with collector_for_the_event_loop():
        assert gc.get_threshold()[0] == YOUNG_COLLECTION_ALLOCATIONS and gc.get_freeze_count() > 0
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
    try:
        with collector_for_the_event_loop():
            raise RuntimeError("a failing run")
    except RuntimeError:
        pass
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
