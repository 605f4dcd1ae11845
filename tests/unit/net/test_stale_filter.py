"""The stale filter over many messages at once (StaleFilter.mark_stale_all, the journaled frames' path)
marks what one call per message marks, with devices appearing and leaving, classes interleaved, copies
repeated and low/full-resolution pairs."""

import numpy as np

from desim.net.delivery import FORGET_AFTER_S, StaleFilter
from desim.net.frames import DELIVERED, OUTCOMES, Message


def _messages(g: np.random.Generator, t0_s: float, k: int, devices: int):
    """k messages from random senders among `devices` with receptions at random receivers: a few
    generation instants shared (copies), both resolutions, three classes."""
    out = []
    for i in range(k):
        sender = int(g.integers(0, devices))
        t_gen_s = t0_s + float(g.integers(0, 6)) * 0.1  # repeated instants: stale copies
        cls = ("bsm", "superframe", "app")[int(g.integers(0, 3))]
        resolution = "low" if g.random() < 0.3 else "full"
        n = int(g.integers(0, min(12, devices)))
        receivers = g.choice(devices, size=n, replace=False).astype(np.int64)
        outcome = np.where(g.random(n) < 0.7, DELIVERED, OUTCOMES.index("collision")).astype(np.int8)
        message = Message(i, cls, f"v{sender}", t_gen_s, b"", resolution=resolution)
        out.append((message, sender, receivers, outcome))
    return out


def test_marking_many_messages_at_once_marks_what_one_call_each_marks():
    g = np.random.default_rng(4)
    one, many = StaleFilter(), StaleFilter()
    marked = 0
    for batch in range(60):
        devices = 10 + batch  # new devices appear (slots given on the way)
        t0_s = batch * 0.5
        msgs = _messages(g, t0_s, int(g.integers(1, 40)), devices)
        expected = [one.mark_stale(o, m.cls, s, r, m.t_gen_s, m.resolution) for m, s, r, o in msgs]
        n = np.array([len(r) for _, _, r, _ in msgs])
        got = many.mark_stale_all(
            np.concatenate([o for *_, o in msgs]),
            np.concatenate([r for _, _, r, _ in msgs]),
            n,
            [m for m, *_ in msgs],
            np.array([s for _, s, _, _ in msgs]),
        )
        assert np.array_equal(got, np.concatenate(expected))
        marked += int(np.count_nonzero(got == OUTCOMES.index("stale")))
        if batch % 7 == 3:  # a device leaves, and those that left long ago give their slots back
            gone = int(g.integers(0, devices))
            for f in (one, many):
                f.forget(gone, t0_s + FORGET_AFTER_S * (batch // 7))
    assert marked > 20  # stale copies were there to be found
