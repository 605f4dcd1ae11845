"""The radio's element pipeline, built and connected for one run (see desim.net.radio for the diagram).

Part of the composition root: every element gets its collaborators here; random streams by name
("radio.cch", "radio.sch", "radio.mac.<channel>", "radio.cellular", "radio.host", "radio.rsu").
"""

from desim.config import RadioSection
from desim.messages.heard_bsms import HeardBsms
from desim.net.cellular import CellularHops, table5_model
from desim.net.cellular_path import CellularPath
from desim.net.codec import Codec
from desim.net.congestion import CongestionControl
from desim.net.delivery import Delivery
from desim.net.devices import DeviceTable
from desim.net.dsrc import DsrcPath
from desim.net.dsrc_reception import DsrcReception
from desim.net.medium import Channel
from desim.net.radio import MODES, Radio
from desim.net.record_level import RecordLevel
from desim.net.router import Router
from desim.net.rsu import RsuRelay
from desim.net.senders.bsm import BsmSender
from desim.net.senders.common import Numbering, SenderKit
from desim.net.senders.simulated_bsm import SimulatedBsmSender
from desim.net.senders.superframe import SuperframeSender
from desim.net.subscriptions import Subscriptions
from desim.net.tap import RecordingTap
from desim.net.zones import Zones
from desim.roles import Role


def assemble_radio(
    cfg: RadioSection, *, kernel, world, recorder, level: RecordLevel, geo_origin_deg, objects, tracks=None
) -> Radio:
    """The run's radio. `level`: which per-receiver rows are recorded; `geo_origin_deg`:
    SumoBridge.geo_origin_deg; `objects`: what superframes carry (Perception or the oracle); `tracks`:
    the Perception simulated BSMs come from (None: none sent)."""
    devices, subscriptions = DeviceTable(world), Subscriptions(kernel)
    tap = RecordingTap(recorder, cfg.pdr_range_m, level)
    if not cfg.enabled:
        return Radio(kernel=kernel, cfg=cfg, devices=devices, subscriptions=subscriptions, tap=tap)
    rng = kernel.rng
    channels = {
        "cch": Channel("cch", cfg.cch, rng.stream("radio.cch")),
        "sch": Channel("sch", cfg.sch, rng.stream("radio.sch")),
    }
    codec, hops = Codec(geo_origin_deg), CellularHops(cfg.cellular, rng.stream("radio.cellular"))
    holes, dead_zones = Zones(cfg.cellular.coverage_holes), Zones(cfg.router.dsrc_dead_zones)
    relay = RsuRelay(kernel=kernel, rsus=_add_rsus(cfg, devices, channels), rng=rng.stream("radio.rsu"))
    delivery = Delivery(
        kernel=kernel,
        devices=devices,
        codec=codec,
        subscriptions=subscriptions,
        relay=relay,
        host_latency=hops.models["host"],
        host_rng=rng.stream("radio.host"),
    )
    reception = DsrcReception(devices=devices, delivery=delivery, tap=tap)
    dsrc = DsrcPath(cfg, kernel=kernel, devices=devices, channels=channels, rngs=rng, tap=tap, out=reception)
    reception.defer_from(dsrc.engines)  # quiet frames end in the engines' journals
    delivery.settle = tap.settle = reception.complete
    cellular = CellularPath(
        cfg.cellular,
        kernel=kernel,
        world=world,
        devices=devices,
        hops=hops,
        holes=holes,
        delivery=delivery,
        tap=tap,
    )
    relay.connect(dsrc=dsrc, cellular=cellular)
    router = Router(
        cfg.router, world=world, codec=codec, dsrc=dsrc, cellular=cellular, holes=holes, dead_zones=dead_zones
    )
    kit = SenderKit(world, devices, codec, Numbering(), router)
    congestion = CongestionControl(channels["cch"]) if cfg.congestion_control else None
    simulated = _simulated_bsms(cfg, kit, subscriptions, tracks)
    senders = (
        BsmSender(kit, congestion=congestion, simulated=simulated),
        SuperframeSender(kit, objects=objects),
    )
    parts = {"kernel": kernel, "cfg": cfg, "devices": devices, "subscriptions": subscriptions, "tap": tap}
    elements = {"dsrc": dsrc, "senders": senders, "kit": kit, "cellular": cellular}
    return Radio(**parts, **elements, forget=delivery.forget)


def _simulated_bsms(cfg: RadioSection, kit: SenderKit, subscriptions: Subscriptions, tracks):
    """With radio.simulated_bsms: the AVs keep the real BSMs they hear (subscribed here) and, given
    tracks, send simulated BSMs for the rest (thesis 6.2.2); else None."""
    if not cfg.simulated_bsms:
        return None
    world = kit.world
    heard = HeardBsms(
        lambda r: r in world.index and world.role[world.index[r]] == int(Role.AV), simulated=False
    )
    subscriptions.subscribe("bsm", heard)
    return None if tracks is None else SimulatedBsmSender(kit, tracks=tracks, heard=heard)


def _add_rsus(cfg: RadioSection, devices: DeviceTable, channels: dict[str, Channel]) -> dict[int, tuple]:
    """Register the RSUs as static devices on both channels (before any vehicle: indices 0..k-1); device
    index -> (its section, relay latency model, backhaul latency model)."""
    rsus = {}
    for i, rsu in enumerate(cfg.rsus):
        device = devices.add(f"rsu{i}", 0.0, True, MODES[cfg.access_rsu], (rsu.x_m, rsu.y_m))
        relay = (rsu.relay_latency or table5_model("rsu_obu")).build()
        rsus[device] = (rsu, relay, rsu.backhaul_latency.build())
        for channel in channels.values():
            channel.ensure_devices(devices.n)
            channel.device_power_dbm[device] = rsu.tx_power_dbm
    return rsus
