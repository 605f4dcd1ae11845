"""Pydantic validation errors -> one line naming the source, the field and what is allowed."""

from pydantic import BaseModel, ValidationError


def format_validation_error(exc: ValidationError, root: type[BaseModel], source: str) -> str:
    """One line for a pydantic error: the source, the field, what is wrong or allowed (typos first)."""
    errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
    first = errors[0]
    loc = first["loc"]
    field_name = (
        "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc).lstrip(".") or "(top level)"
    )
    if first["type"] == "extra_forbidden":
        model = model_at(root, loc[:-1])
        allowed = ", ".join(f.alias or n for n, f in model.model_fields.items()) if model else "none"
        message = f"unknown key; allowed here: {allowed}"
    elif first["type"] == "missing":
        message = "required key is missing"
    else:
        message = first["msg"].removeprefix("Value error, ")
        if "input" in first and first["type"] not in ("model_type", "dict_type", "value_error"):
            message += f" (got {first['input']!r})"
    more = f" (+{len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{source}: {field_name}: {message.splitlines()[0]}{more}"


def model_at(root: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The pydantic model at a location (field names or aliases; list indices skipped), if any."""
    model: type[BaseModel] | None = root
    for part in loc:
        if isinstance(part, int):
            continue
        fields = {f.alias or n: f for n, f in model.model_fields.items()}
        if part not in fields:
            return None
        annotation = fields[part].annotation
        args = getattr(annotation, "__args__", (annotation,))
        model = next((a for a in args if isinstance(a, type) and issubclass(a, BaseModel)), None)
        if model is None:
            return None
    return model
