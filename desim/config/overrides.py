"""`--set dotted.key=value` overrides: parsed as TOML values and applied to a config table."""

import tomllib

from desim.errors import ConfigError


def parse_override(text: str) -> tuple[list[str], object]:
    """'a.b.c=value' -> (['a', 'b', 'c'], value); the value is read as TOML, else kept as a string."""
    key, sep, raw = text.partition("=")
    parts = key.strip().split(".")
    if not sep or not all(p.strip() for p in parts):
        raise ConfigError(f"--set {text!r}: expected dotted.key=value, e.g. roles.av_share=0.5")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return [p.strip() for p in parts], value


def apply_override(data: dict, parts: list[str], value: object) -> None:
    """Set data[parts[0]][parts[1]]... = value, creating tables on the way."""
    node = data
    for i, part in enumerate(parts[:-1]):
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"--set {'.'.join(parts)}: {'.'.join(parts[: i + 1])} is a value, not a table")
    node[parts[-1]] = value
