"""desim: a discrete-event co-simulator for connected and autonomous vehicles.

SimPy drives SUMO in-process (libsumo); see ../shared/DESIGN.md for the data flow of a run.

    import desim
    run = desim.run("lane_change/setting1", duration_s=60)   # -> desim.Run (summary, table(), config)

The API (desim.api) is imported on first use, so `import desim` stays light.
"""

from desim.errors import ApplicationError, ConfigError, DesimError, SumoError

__version__ = "0.1.0"
__all__ = ["ApplicationError", "ConfigError", "DesimError", "Run", "SumoError", "load", "run", "sweep"]
_API = ("Run", "load", "run", "sweep")


def __getattr__(name: str):
    """desim.run / sweep / load / Run, from desim.api when first asked for."""
    if name in _API or name == "api":
        import importlib

        api = importlib.import_module("desim.api")
        return api if name == "api" else getattr(api, name)
    raise AttributeError(f"module 'desim' has no attribute {name!r}")
