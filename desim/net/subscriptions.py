"""Applications' subscriptions: each gets the accepted deliveries of its message classes, at the host.

handler(receiver_id, message, t_s) runs at the delivery's host arrival time (a DELIVER call: Kernel.call_at);
message.decoded holds the decoded payload. Only what the radio delivered and accepted is handed over.
"""

from collections.abc import Callable

from desim.kernel.env import Priority
from desim.net.batches import Delivered

Handler = Callable[[str, object, float], None]


class Subscriptions:
    """subscribe(cls, handler); put(Delivered) schedules the hand-over to every handler of the class."""

    def __init__(self, kernel):
        self.kernel = kernel
        self.handlers: dict[str, list[Handler]] = {"bsm": [], "superframe": []}

    def add_class(self, cls: str) -> None:
        """Accept subscriptions to an application's message class (desim.apps)."""
        self.handlers.setdefault(cls, [])

    def subscribe(self, cls: str, handler: Handler) -> None:
        """handler(receiver_id, message, t_s) for every accepted delivery of class `cls`."""
        if cls not in self.handlers:
            raise ValueError(f"subscribe: unknown message class {cls!r}; allowed: {', '.join(self.handlers)}")
        self.handlers[cls].append(handler)

    def wants(self, cls: str) -> bool:
        """Whether anyone subscribes to the class (a message nobody reads is not decoded)."""
        return bool(self.handlers[cls])

    def put(self, item: Delivered) -> None:
        message, t_s = item.message, item.t_s
        handlers = self.handlers[message.cls]
        self.kernel.call_at(
            t_s, Priority.DELIVER, "app.deliver", _hand_over, handlers, item.receiver_id, message, t_s
        )


def _hand_over(handlers: list[Handler], receiver_id: str, message, t_s: float) -> None:
    """A delivery at the host: every handler of its class, in subscription order."""
    for handler in handlers:
        handler(receiver_id, message, t_s)
