"""The replay page: page.html (plain JavaScript on a canvas) with the run's data embedded as JSON."""

import json
from pathlib import Path

from analysis.replay.data import replay_data
from desim.errors import ConfigError

TEMPLATE = Path(__file__).with_name("page.html")
VIEW_NAME = "view.html"
"""The page's default name, in the run folder (desim report links to it)."""


def write_view(folder: str | Path, out: str | Path | None = None) -> Path:
    """Write the replay of run folder `folder` to `out` (default: <folder>/view.html); returns its path."""
    folder = Path(folder)
    out = Path(out) if out is not None else folder / VIEW_NAME
    data = json.dumps(replay_data(folder), separators=(",", ":"), allow_nan=False, default=_plain)
    html = TEMPLATE.read_text().replace("__DATA__", data.replace("</", "<\\/"))
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(html)
    except OSError as exc:
        raise ConfigError(f"view: cannot write --out {out}: {exc.strerror}") from None
    return out


def _plain(value):
    """numpy scalars and NaN-free values for JSON."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")
