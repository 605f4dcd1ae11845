"""Applications' messages on the run's radio: their classes declared on every element, sent through the
same router, DSRC path (MAC, medium) or cellular path, delivery and recording tap as BSMs and superframes,
so they appear in messages.parquet with their class and count against the channel like any frame."""

from collections.abc import Callable

from desim.apps.base import AppMessage, MessageClass
from desim.net.batches import Outgoing
from desim.net.frames import Message
from desim.net.radio import Radio


def _raw(payload: bytes) -> bytes:
    """An application's payload is handed over as it arrived (the application decodes it)."""
    return payload


class AppRadio:
    """declare(MessageClass) once per class, then send(); subscribe() to deliveries of a class."""

    def __init__(self, radio: Radio):
        self.radio = radio
        self.classes: dict[str, MessageClass] = {}
        self._last_sent_s: dict[tuple[str, str], float] = {}

    @property
    def enabled(self) -> bool:
        return self.radio.enabled

    def declare(self, cls: MessageClass) -> None:
        """Make every element of the radio carry, count and deliver `cls` (radio off: nothing to do)."""
        if cls.name in self.classes:
            raise ValueError(f"message class {cls.name!r} is declared twice")
        self.classes[cls.name] = cls
        self.radio.subscriptions.add_class(cls.name)
        if not self.enabled:
            return
        kit = self.radio.kit
        kit.out.add_class(cls.name, cls.path)
        kit.codec.add_class(cls.name, _raw)
        self.radio.dsrc.add_class(cls.name, channel=cls.channel, psid=cls.psid, ac=cls.access_category)
        self.radio.cellular.add_class(cls.name, cls.receivers)
        self.radio.tap.add_class(cls.name)

    def send(self, cls: str, sender_id: str, payload: bytes, now_s: float, size_bytes: int | None) -> bool:
        """Send `payload` (padded with zeros to size_bytes, which sizes the airtime) from vehicle
        sender_id now; False if it was not sent (no radio, not a connected vehicle, over max_rate_hz)."""
        spec = self.classes.get(cls)
        if spec is None:
            raise ValueError(f"send: message class {cls!r} is not declared (Application.message_classes)")
        if not self._may_send(spec, sender_id, now_s):
            return False
        self._last_sent_s[(cls, sender_id)] = now_s
        if size_bytes is not None:
            if size_bytes < len(payload):
                raise ValueError(f"send: size_bytes {size_bytes} < payload of {len(payload)} bytes")
            payload = payload + bytes(size_bytes - len(payload))
        kit = self.radio.kit
        message = Message(kit.numbering.next_id(), cls, sender_id, now_s, payload)
        kit.out.put(Outgoing(message, kit.devices.index[sender_id], kit.world.index[sender_id]))
        return True

    def _may_send(self, spec: MessageClass, sender_id: str, now_s: float) -> bool:
        """The radio is on, the sender has a DSRC device (with an SCH radio for an SCH class) and is in the
        network, and max_rate_hz allows."""
        if not self.enabled:
            return False
        kit = self.radio.kit
        device = kit.devices.index.get(sender_id)
        if device is None or not kit.devices.present[device] or sender_id not in kit.world.index:
            return False
        if spec.channel == "sch" and spec.path != "cellular" and not kit.devices.has_sch[device]:
            return False  # only AVs have a service-channel radio (desim.net.radio.Radio.on_departure)
        last_s = self._last_sent_s.get((spec.name, sender_id))
        return spec.max_rate_hz is None or last_s is None or now_s - last_s >= 1.0 / spec.max_rate_hz - 1e-9

    def subscribe(self, cls: str, handler: Callable[[AppMessage], None]) -> None:
        """handler(AppMessage) for every accepted delivery of `cls` to a vehicle."""

        def deliver(receiver_id: str, message: Message, t_s: float) -> None:
            handler(
                AppMessage(
                    message.cls,
                    message.sender_id,
                    receiver_id,
                    message.t_gen_s,
                    t_s,
                    message.payload,
                    message.decoded,
                )
            )

        self.radio.subscribe(cls, deliver)
