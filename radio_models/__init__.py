"""Radio plug-ins (path loss, shadowing, fading, reception, latency) and 802.11p, 1609.4, J2945/1 helpers.

Importing the package registers every model; build one with `create(name, **params)`. A model is a
`radio_models.validate.Model` subclass under `@model(kind, name)`, its real parameters declared with
`real(default, ge=..., gt=...)`.
"""

from radio_models import error_rate, fading, latency, pathloss, reception, shadowing
from radio_models.phy80211p import (
    airtime_s,
    dbm_to_mw,
    mw_to_dbm,
    nakagami_reception_probability,
    thermal_noise_dbm,
)
from radio_models.registry import available, create, kind_of, model, register

__all__ = [
    "airtime_s",
    "available",
    "create",
    "dbm_to_mw",
    "error_rate",
    "fading",
    "kind_of",
    "latency",
    "model",
    "mw_to_dbm",
    "nakagami_reception_probability",
    "pathloss",
    "reception",
    "register",
    "shadowing",
    "thermal_noise_dbm",
]
