"""Building blocks of the config sections: a strict section, a plug-in model chosen by name, an area."""

from pydantic import BaseModel, ConfigDict, Field, model_validator


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ModelSpec(BaseModel):
    """A plug-in model chosen by name: `{ type = "nakagami", m_near = 1.5 }` (radio_models registry)."""

    model_config = ConfigDict(extra="allow")
    type: str

    @property
    def params(self) -> dict:
        return dict(self.model_extra or {})

    def build(self):
        """The model instance (radio_models.create)."""
        import radio_models

        return radio_models.create(self.type, **self.params)

    @model_validator(mode="after")
    def _known(self):
        try:
            self.build()
        except (ValueError, TypeError) as exc:
            raise ValueError(str(exc).splitlines()[0]) from None
        return self


class Zone(Section):
    """An area: a polygon (network metres), a rectangle, or a road interval on one edge."""

    polygon_m: list[tuple[float, float]] | None = Field(None, min_length=3)
    x_min_m: float = -float("inf")
    x_max_m: float = float("inf")
    y_min_m: float = -float("inf")
    y_max_m: float = float("inf")
    edge: str | None = None
    """Road interval: vehicles on this SUMO edge between from_m and to_m (lane position)."""
    from_m: float = 0.0
    to_m: float = float("inf")
