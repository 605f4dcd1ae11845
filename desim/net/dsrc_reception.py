"""The end of a DSRC frame: the medium's verdicts become records, and each accepted reception a delivery.

A reception the channel delivered is then decoded and stale-filtered (desim.net.delivery); an accepted
one adds the OBU -> host hand-over latency and goes on as a Delivered (to an RSU's relay or to the
subscribed applications). The tap gets one DsrcFrame per frame: the transmission, every candidate
reception and the hops (access, airtime, propagation, host).

Quiet frames: a frame of a class no part receives (no subscriber, no RSU to relay it: `quiet`) needs its
end only to be recorded, so a channel engine keeps it in its journal instead of returning to Python
(desim.net.engine). `complete` finishes the journaled frames in bulk, in end order across the engines,
exactly as `put` would have one by one: it runs before anything their ends change is read or changed
(the stale filter, the host latency draws, the tap's records: Delivery and RecordingTap call it first).
"""

import numpy as np

from desim.net.batches import Aired, Delivered, DsrcFrame, DsrcFrames
from desim.net.devices import DeviceTable
from desim.net.frames import DELIVERED
from desim.net.medium import SPEED_OF_LIGHT_MPS


class DsrcReception:
    """put(Aired): filter, time, record and pass on every reception of one ended frame."""

    def __init__(self, *, devices: DeviceTable, delivery, tap):
        self.devices, self.delivery, self.tap = devices, delivery, tap
        self.engines: list = []
        """Channel engines whose quiet frames this completes (`defer_from`)."""

    def defer_from(self, engines: list) -> None:
        """Let the channel engines journal their quiet frames; `complete` takes them."""
        self.engines = list(engines)
        for engine in self.engines:
            engine.defer(self.quiet, self.complete)

    def quiet(self, cls: str) -> bool:
        """Whether a frame of this class ends only to be recorded (no delivery goes anywhere)."""
        return not self.delivery.wanted(cls)

    def put(self, aired: Aired) -> None:
        self.complete()
        frame, message = aired.frame, aired.frame.message
        outcome = self.delivery.accept(message, aired.outcome, aired.candidates)
        delivered = (outcome == DELIVERED).nonzero()[0]
        host_s = np.asarray(self.delivery.host_latency_s(len(delivered)), dtype=float)
        ids = self.devices.ids
        relay = ids[frame.device] if self.devices.is_rsu[frame.device] else ""
        self.tap.put(DsrcFrame(aired, outcome, delivered, host_s, ids, relay))
        if len(delivered) and self.delivery.wanted(message.cls):
            arrival_s = aired.arrival_s[delivered] + host_s
            for device, t_s in zip(aired.candidates[delivered].tolist(), arrival_s.tolist(), strict=True):
                self.delivery.put(Delivered(message, ids[device], device, t_s))

    def complete(self) -> None:
        """The engines' journaled frames, in end order, filtered, timed and recorded as `put` does."""
        parts = [j for j in (engine.journal() for engine in self.engines) if j is not None]
        if not parts:
            return
        if len(parts) == 1:  # one engine's frames: in end order already, its arrays taken as they are
            (j,) = parts
            frames, channel = j.frames, np.full(len(j.frames), j.channel, np.int16)
            n, times_s, cand, outcome, links = j.n_candidates, j.times_s, j.candidates, j.outcome, j.links
        else:  # frames of several engines: in end order
            frames = [f for j in parts for f in j.frames]
            channel = np.concatenate([np.full(len(j.frames), j.channel, np.int16) for j in parts])
            n, times_s, cand, outcome, links = (
                np.concatenate([getattr(j, name) for j in parts], axis=-1 if name == "links" else 0)
                for name in ("n_candidates", "times_s", "candidates", "outcome", "links")
            )
            order = np.argsort(np.concatenate([j.seq for j in parts]), kind="stable")
            first = np.cumsum(n) - n
            rows = np.repeat(first[order] - (np.cumsum(n[order]) - n[order]), n[order])
            rows += np.arange(len(rows))
            frames, channel, n, times_s = (
                [frames[i] for i in order.tolist()],
                channel[order],
                n[order],
                times_s[order],
            )
            cand, outcome, links = cand[rows], outcome[rows], links[:, rows]
        outcome = self.delivery.accept_all([f.message for f in frames], outcome, cand, n)
        host_s = np.asarray(self.delivery.host_latency_s(int(np.count_nonzero(outcome == DELIVERED))), float)
        end_s = np.divide(links[0], SPEED_OF_LIGHT_MPS)
        end_s += np.repeat(times_s[:, 1], n)
        self.tap.put(
            DsrcFrames(
                frames, channel, times_s[:, 0].copy(), times_s[:, 1].copy(), n, cand, outcome, end_s,
                links[0], links[1], links[2], host_s, self.devices.ids,
            )
        )  # fmt: skip
