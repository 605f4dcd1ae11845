"""Applications named in a scenario: `class = "package.module:ClassName"` -> the class, then an instance.

The module is imported as Python would from the current folder (so `examples.eebl:Eebl` works from the
project's root), the class must subclass desim.apps.Application, and the parameters must fit its
constructor; every failure is one ValueError line (the config turns it into a ConfigError)."""

import importlib
import inspect
import os
import sys

from desim.apps.base import Application
from desim.errors import ApplicationError


def application_class(target: str) -> type[Application]:
    """The class at "package.module:ClassName"."""
    module_name, sep, class_name = target.partition(":")
    if not sep or not module_name or not class_name:
        raise ValueError(f"class {target!r}: expected 'package.module:ClassName'")
    cwd = os.getcwd()
    if cwd not in sys.path:
        sys.path.append(cwd)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"class {target!r}: cannot import {module_name} ({exc})") from None
    cls = getattr(module, class_name, None)
    if not (inspect.isclass(cls) and issubclass(cls, Application)):
        raise ValueError(f"class {target!r}: {class_name} is not a desim.apps.Application subclass")
    return cls


def check_parameters(cls: type[Application], params: dict[str, object]) -> None:
    """ValueError naming the parameter unless `params` fit the constructor's keywords."""
    try:
        inspect.signature(cls).bind(**params)
    except TypeError as exc:
        allowed = [p for p in inspect.signature(cls).parameters if p not in ("self", "args", "kwargs")]
        raise ValueError(f"{cls.__name__}: {exc}; parameters: {', '.join(allowed) or 'none'}") from None


def build(target: str, params: dict[str, object], name: str | None) -> Application:
    """An instance of the class at `target` with `params`; `name` (if given) replaces its default name."""
    cls = application_class(target)
    check_parameters(cls, params)
    try:
        app = cls(**params)
    except Exception as exc:
        first = (str(exc).splitlines() or [""])[0]
        label = name or cls.__name__.lower()
        raise ApplicationError(f"application {label}: __init__ raised {type(exc).__name__}: {first}") from exc
    if name:
        app.name = name
    return app
