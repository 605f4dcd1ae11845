"""`[[applications]]`: user applications of a scenario (desim.apps), by class path and parameters.

[[applications]]
class = "examples.eebl:Eebl"    # package.module:ClassName, importable from the current folder
name = "eebl"                   # optional: prefix of its summary keys and tables
decel_threshold_mps2 = 4.0      # any other key is a constructor parameter
"""

import re

from pydantic import BaseModel, ConfigDict, Field, model_serializer, model_validator

NAME_PATTERN = r"^[a-z][a-z0-9_]*$"


class ApplicationSpec(BaseModel):
    model_config = ConfigDict(extra="allow", populate_by_name=True)
    class_: str = Field(alias="class", min_length=3)
    """"package.module:ClassName" of a desim.apps.Application subclass."""
    name: str | None = Field(None, pattern=NAME_PATTERN)

    @property
    def params(self) -> dict[str, object]:
        return dict(self.model_extra or {})

    @model_validator(mode="after")
    def _importable(self):
        from desim.apps.loading import application_class, check_parameters

        check_parameters(application_class(self.class_), self.params)
        if self.name is None and not re.match(NAME_PATTERN, self.class_.rpartition(":")[2].lower()):
            raise ValueError(f"class {self.class_!r}: give a name (lower case, digits, _)")
        return self

    @model_serializer(mode="wrap")
    def _as_toml(self, handler):
        """Written back as it is read: `class`, not the attribute name class_."""
        data = handler(self)
        data["class"] = data.pop("class_")
        return data

    def build(self):
        """A new instance of the application (one per run)."""
        from desim.apps.loading import build

        return build(self.class_, self.params, self.name)
