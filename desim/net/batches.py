"""Typed records that the radio's elements hand each other (DESIGN step 4).

sender -> Outgoing -> router -> DsrcSend / CellularSend -> DSRC or cellular path -> Delivered ->
RSU relay or subscribed applications. The recording tap observes Transmitted, Receptions and Hops, and
a DsrcFrame for each ended DSRC frame (which stands for one of each: it is expanded at the tap's drain)
or a DsrcFrames for many (the quiet frames a channel engine journaled).
Named tuples: thousands are made per simulated second, and they are the cheapest typed record to build.
"""

from typing import NamedTuple

import numpy as np

from desim.messages import Superframe
from desim.net.frames import Frame, Message
from desim.recorder import Coded


class Outgoing(NamedTuple):
    """A message a vehicle sends now, before the router chooses its path."""

    message: Message
    device: int
    """The sender's device index (desim.net.devices.DeviceTable)."""
    row: int
    """The sender's World row (its position and lane, for zones and the cellular geocast)."""
    superframe: Superframe | None = None
    """The object list of a superframe message (the router's split policy reduces it)."""


class DsrcSend(NamedTuple):
    """A message to queue at a device on the DSRC channel of its class."""

    message: Message
    device: int


class CellularSend(NamedTuple):
    """A message to send up the cellular path and down to the receivers near `origin_xy_m`."""

    message: Message
    origin_xy_m: tuple[float, float]
    sender_in_hole: bool
    """The sender is in a coverage hole: it reaches nobody (outcome dead_zone)."""
    uplink: object = None
    """A latency model replacing the uplink's (an RSU's wired backhaul), or None."""


class Aired(NamedTuple):
    """A DSRC frame that ended, with the medium's verdict for every candidate receiver."""

    frame: Frame
    t_start_s: float
    t_end_s: float
    channel: int
    """US DSRC channel number (178, 172, ...)."""
    candidates: np.ndarray
    """(n,) device indices, ascending."""
    outcome: np.ndarray
    """(n,) int8 outcome codes (desim.net.frames.OUTCOMES)."""
    arrival_s: np.ndarray
    """(n,) end of the frame at each receiver (propagation included)."""
    distance_m: np.ndarray
    mean_rx_dbm: np.ndarray
    """(n,) received power with path loss and shadowing, without fading."""
    rx_power_dbm: np.ndarray
    """(n,) received power of this frame (fading included)."""
    sinr_db: np.ndarray


class Delivered(NamedTuple):
    """One accepted delivery of a message to one device, at the host at `t_s`."""

    message: Message
    receiver_id: str
    device: int
    t_s: float


class Transmitted(NamedTuple):
    """One transmission, for the `messages` table (event "tx")."""

    message: Message
    path: str
    """"dsrc" or "cellular"."""
    channel: int
    """DSRC channel number, 0 for cellular."""
    t_start_s: float
    payload_bytes: int
    frame_bytes: int
    outcome: str = "sent"
    """"sent", or "queue_drop" / "dead_zone" for a transmission that never left."""
    relay: str = ""
    """The RSU that rebroadcast it, else ""."""


class Receptions(NamedTuple):
    """Candidate receptions of one transmission, for the `messages` table (event "rx"); arrays are
    aligned with `receivers`. Power columns are None where the path has none (cellular)."""

    message: Message
    path: str
    channel: int
    t_start_s: float
    receivers: list[str] | Coded
    """Receiver ids, or (DSRC) their device indices into DeviceTable.ids."""
    outcome: np.ndarray
    """(n,) int8 outcome codes."""
    arrival_s: np.ndarray
    """(n,) host arrival times (used where delivered)."""
    payload_bytes: int
    frame_bytes: int
    distance_m: np.ndarray | None = None
    rx_power_dbm: np.ndarray | None = None
    sinr_db: np.ndarray | None = None
    relay: str = ""


class Hops(NamedTuple):
    """Latency hops of a delivered message, for the `latency` table: with `receiver` a list (or Coded:
    device indices into DeviceTable.ids), one array per hop aligned with it; with a string ("" before
    the receivers part), one float per hop."""

    message: Message
    path: str
    receiver: str | list[str] | Coded
    hops: dict[str, object]
    channel: int = 0
    """DSRC channel number, 0 for cellular (keys the latency histograms)."""
    relay: str = ""
    """The RSU that rebroadcast it, else ""."""


class DsrcFrame(NamedTuple):
    """An ended DSRC frame for the recording tap, one record per frame: it stands for a Transmitted (path
    "dsrc"), a Receptions of every candidate (arrival at the host where accepted) and two Hops (access and
    airtime; propagation and host of each accepted reception), whose rows the tap builds for a block of
    frames at once (desim.net.tap_dsrc)."""

    aired: Aired
    outcome: np.ndarray
    """(n,) outcome codes after decoding and the stale filter."""
    delivered: np.ndarray
    """Indices into aired.candidates of the accepted receptions."""
    host_s: np.ndarray
    """(len(delivered),) OBU -> host latency of the accepted receptions, s."""
    ids: list[str]
    """Device ids by device index (DeviceTable.ids)."""
    relay: str = ""
    """The RSU that sent it (a rebroadcast), else ""."""

    @property
    def message(self) -> Message:
        return self.aired.frame.message


class DsrcFrames(NamedTuple):
    """Ended DSRC frames for the recording tap as columns, each standing for a DsrcFrame (relay ""): the
    quiet frames of the channel engines (desim.net.engine), completed in bulk (desim.net.dsrc_reception).
    Per frame (F); per candidate (C, frames in order); per accepted reception (candidates delivered)."""

    frames: list[Frame]
    channel: np.ndarray
    """(F,) US DSRC channel numbers."""
    t_start_s: np.ndarray
    t_end_s: np.ndarray
    n_candidates: np.ndarray
    candidates: np.ndarray
    """(C,) device indices."""
    outcome: np.ndarray
    """(C,) outcome codes after decoding and the stale filter."""
    end_s: np.ndarray
    """(C,) end of the frame at each candidate (propagation included)."""
    distance_m: np.ndarray
    rx_power_dbm: np.ndarray
    sinr_db: np.ndarray
    host_s: np.ndarray
    """(accepted,) OBU -> host latency of the accepted receptions, s."""
    ids: list[str]
    """Device ids by device index (DeviceTable.ids)."""
