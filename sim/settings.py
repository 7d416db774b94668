"""One statement per setting: its unit, its meaning and the bounds a scenario file may give it.

A part declares each of its settings once, on its config's field, as ``typing.Annotated`` metadata:

    horizon: Annotated[int, Setting("steps", "prediction horizon P", ge=2, le=200)] = 30

The pure packages (``quadtrack.control``, ``quadtrack.estimation``) do so on their dataclasses, which is why this
module imports nothing (no pydantic, nothing else of quadtrack); the scenario's sections are derived from those
declarations (``quadtrack.section.derived``), and the JSON schema, the site's table of keys and the units in
error messages read them (``quadtrack.keys``). The pydantic sections of the simulated parts carry the same
``Setting`` next to their pydantic bounds (``Field(gt=...)``), without bounds of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

MAX_DURATION_S = 3600.0  # the longest run a scenario may ask for (a year-long run is a mistake)


@dataclass(frozen=True)
class Setting:
    """A setting's unit ('' if it has none), its meaning (a phrase; `code` in backticks), and its bounds.

    The bounds hold for a number, for each number of a tuple of them, and for the value of an optional one
    (``None`` always passes); a scenario file that breaks one is refused with the bound and the unit.
    """

    unit: str
    meaning: str
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None

    def __post_init__(self) -> None:
        if not self.meaning.strip():
            raise ValueError("a setting needs a meaning")

    @property
    def bounds(self) -> dict[str, float]:
        """The bounds given, by pydantic's names (``ge``, ``gt``, ``le``, ``lt``)."""
        given = {"ge": self.ge, "gt": self.gt, "le": self.le, "lt": self.lt}
        return {name: value for name, value in given.items() if value is not None}
