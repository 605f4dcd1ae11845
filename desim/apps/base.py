"""What a user V2X application is: a class with a few hooks, its own message classes, and what it receives.

An application subclasses `Application` and overrides the hooks it needs:

    started(ctx)              once, when SUMO has started (before the first step)
    on_step(ctx, t_s)         every SUMO step, or every `period_s` if the class sets one
    on_message(ctx, message)  each accepted delivery of a class in `subscribes` (its own or "bsm")
    finished(ctx) -> dict     once, after the last step: summary keys (prefixed "<name>_" in summary.json)

`ctx` (desim.apps.context.AppContext) is its handle on the run: clock, RNG stream, fleet, perceived world,
sending, vehicle commands, its own tables. Constructor keyword arguments are the application's parameters
(from `[[applications]]` in the scenario TOML, or given directly to desim.run(applications=[...])).
"""

from dataclasses import dataclass
from typing import Literal

from desim.roles import Role

AccessCategory = Literal["AC_VO", "AC_VI", "AC_BE", "AC_BK"]


@dataclass(frozen=True)
class MessageClass:
    """A message class of an application: how its messages travel (IEEE 1609.4 / SAE J2945/1 terms)."""

    name: str
    """Class name, as in messages.parquet's `cls` (not "bsm" or "superframe")."""
    path: Literal["dsrc", "cellular", "both"] = "dsrc"
    """DSRC, the cellular/cloud path (geocast within radio.cellular.relevance_radius_m), or both."""
    channel: Literal["cch", "sch"] = "cch"
    """DSRC channel: control (178) or service (172) channel; only AVs have a service-channel radio (a
    vehicle without one cannot send on it). Senders that all send at the same instant start in the same
    EDCA slot and collide (half duplex): spread sends over time as BSM phases do."""
    access_category: AccessCategory = "AC_VO"
    """EDCA access category (IEEE 802.11-2016 10.22.2); safety warnings use AC_VO."""
    psid: int = 0x20
    """IEEE 1609.12 PSID of its WSMP header (sizes the frame): 0x20 is the BSM's (SAE J2735 safety
    messages share it: our choice for a warning)."""
    max_rate_hz: float | None = None
    """At most this many messages per second per sender (later sends are refused); None: no limit."""
    receivers: tuple[Role, ...] = (Role.AV, Role.CONNECTED)
    """Roles that receive it over cellular (every DSRC device in range receives it on DSRC)."""

    def __post_init__(self):
        if self.name in ("bsm", "superframe") or not self.name.isidentifier():
            raise ValueError(f"message class {self.name!r}: a new identifier, not bsm or superframe")
        if self.max_rate_hz is not None and not self.max_rate_hz > 0:
            raise ValueError(f"message class {self.name}: max_rate_hz must be > 0 (got {self.max_rate_hz})")


@dataclass(frozen=True, slots=True)
class AppMessage:
    """One accepted delivery, handed to on_message at the receiver's host."""

    cls: str
    sender_id: str
    receiver_id: str
    t_gen_s: float
    """When the sender generated it, s (run time)."""
    t_s: float
    """When it reached the receiver's host, s (run time)."""
    payload: bytes
    value: object
    """The decoded payload: the bytes for an application class, BSM fields for "bsm"."""


class Application:
    """Base class of a user application; override the hooks you need (module docstring)."""

    name: str = ""
    """Prefix of its summary keys and tables; default: the class name in lower case (or the TOML `name`)."""
    period_s: float | None = None
    """on_step every period_s (its own schedule, at k * period_s); None: at every SUMO step."""
    message_classes: tuple[MessageClass, ...] = ()
    """The classes it sends (declared on the radio before the run)."""
    subscribes: tuple[str, ...] = ()
    """The classes whose deliveries it receives in on_message."""

    def started(self, ctx) -> None:
        """Once, when SUMO has started, before the first step."""

    def on_step(self, ctx, t_s: float) -> None:
        """At every SUMO step (after the World is refreshed), or every period_s."""

    def on_message(self, ctx, message: AppMessage) -> None:
        """An accepted delivery of a subscribed class, at the receiver's host."""

    def finished(self, ctx) -> dict[str, object]:
        """After the run: summary keys (without the "<name>_" prefix the run adds)."""
        return {}
