"""The radio of a run as the rest of the run sees it: devices, subscriptions, the senders to schedule and
the radio keys of summary.json. desim.experiment.radio_assembly builds its element pipeline:

    BsmSender (+ SimulatedBsmSender) -+
    SuperframeSender -----------------+-> Router -+-> DsrcPath (MAC, Medium) -> DsrcReception -+
                                                  +-> CellularPath (up, cloud, down) ----------+
                                                                                               v
                   RsuRelay (rebroadcast on DSRC, backhaul to the cloud) <- Delivery (decode, stale)
                                                                              +-> Subscriptions (apps)
    every element -> RecordingTap (messages, latency, counters)
"""

from desim.net.devices import ALTERNATING, CONTINUOUS, DeviceTable
from desim.roles import Role
from desim.sumo.stepper import Departure

MODES = {"continuous": CONTINUOUS, "alternating": ALTERNATING}


class Radio:
    """Device registration (departure / arrival hooks), subscriptions and the summary of the radio."""

    def __init__(
        self,
        *,
        kernel,
        cfg,
        devices: DeviceTable,
        subscriptions,
        tap,
        dsrc=None,
        senders=(),
        forget=None,
        kit=None,
        cellular=None,
    ):
        """`dsrc` and `senders` (BSM, superframe: their `on_schedule` are wired to the schedules) are
        None and () when the radio is off; `forget(device, t_s)` is told of every device that left
        (the stale filter, which frees its state). `kit` (the senders' SenderKit) and `cellular` (the
        cellular path) are what applications' senders use (desim.apps), None when the radio is off."""
        self.kernel, self.cfg, self.devices, self.forget = kernel, cfg, devices, forget
        self.kit, self.cellular = kit, cellular
        self.subscriptions, self.tap, self.dsrc = subscriptions, tap, dsrc
        self.bsm_sender, self.superframe_sender = senders if senders else (None, None)

    @property
    def enabled(self) -> bool:
        return self.dsrc is not None

    def subscribe(self, cls: str, handler) -> None:
        """handler(receiver_id, message, t_s) for every accepted delivery of `cls` ("bsm", "superframe")."""
        self.subscriptions.subscribe(cls, handler)

    def on_departure(self, d: Departure) -> None:
        """Connected vehicles and AVs get a DSRC device (AVs a service-channel radio too)."""
        if d.role in (Role.AV, Role.CONNECTED):
            mode = self.cfg.access_av if d.role == Role.AV else self.cfg.access_connected
            self.devices.add(d.vehicle_id, self.kernel.now, d.role == Role.AV, MODES[mode])

    def on_arrival(self, vehicle_id: str, t_s: float) -> None:
        self.devices.remove(vehicle_id, t_s)
        device = self.devices.index.get(vehicle_id)
        if self.forget is not None and device is not None:
            self.forget(device, t_s)

    def finish(self) -> None:
        """After the run: the tap writes its online aggregates."""
        self.tap.finish()

    def summary(self) -> dict[str, object]:
        cbr = self.dsrc.cbr_cch_mean() if self.enabled else None
        links = self.dsrc.links_evaluated if self.enabled else 0
        return {**self.tap.summary(cbr), "dsrc_links_evaluated": links}
