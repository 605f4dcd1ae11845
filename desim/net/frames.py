"""What travels: messages (one generation of one sender) and their DSRC frames."""

from dataclasses import dataclass, field

OUTCOMES = (
    "delivered",
    "out_of_range",
    "below_sensitivity",
    "fading",
    "collision",
    "half_duplex",
    "channel_interval",
    "queue_drop",
    "dead_zone",
    "stale",
    "decode_error",
    "cellular_loss",
    "receiver_busy",
)
(
    DELIVERED,
    OUT_OF_RANGE,
    BELOW_SENSITIVITY,
    FADING,
    COLLISION,
    HALF_DUPLEX,
    CHANNEL_INTERVAL,
    QUEUE_DROP,
    DEAD_ZONE,
    STALE,
    DECODE_ERROR,
    CELLULAR_LOSS,
    RECEIVER_BUSY,
) = range(len(OUTCOMES))


@dataclass
class Message:
    """One encoded message of one sender, sent over one or more paths."""

    msg_id: int
    cls: str  # "bsm" or "superframe"
    sender_id: str
    t_gen_s: float
    payload: bytes
    resolution: str = "full"  # "low" for the DSRC copy of a split message (thesis 6.1.3)
    decoded: object = field(default=None, repr=False)
    decode_failed: bool = False
    simulated_for: str = ""
    """A simulated BSM (thesis 6.2.2): "<sender>/track<id>", the tracked vehicle it reports; "" if real."""

    @property
    def simulated(self) -> bool:
        """Whether this is a simulated BSM, sent by an AV on behalf of a non-connected vehicle it tracks."""
        return bool(self.simulated_for)


@dataclass
class Frame:
    """A message queued for one DSRC channel at one device."""

    message: Message
    device: int
    channel: str  # "cch" or "sch"
    ac: str
    mpdu_bytes: int
    t_enqueue_s: float
