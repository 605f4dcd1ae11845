"""User V2X applications as plug-ins: subclass Application, declare MessageClass-es, override hooks.

See desim.apps.base for the hooks and desim.apps.context for what `ctx` offers; README "Applications".
"""

from desim.apps.base import AccessCategory, Application, AppMessage, MessageClass
from desim.apps.context import AppContext, PerceivedWorld, VehicleState

__all__ = [
    "AccessCategory",
    "AppContext",
    "AppMessage",
    "Application",
    "MessageClass",
    "PerceivedWorld",
    "VehicleState",
]
