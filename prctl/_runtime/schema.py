"""One validator for every TOML file prctl reads (ship.toml, sweep files, study files): declared keys, types,
ranges and choices, checked before any work, each failure naming the file, the table and the key.

A schema maps each key of a table to a :class:`Key`; a key not in the schema is an error (an option that would
be ignored), unless the table is declared ``open`` (informational tables, e.g. provenance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from prctl.errors import PrctlError

__all__ = ["Key", "check_table", "exactly_one", "KINDS", "ANY", "NUMBER", "POSITIVE", "BOOLEAN", "COUNT",
           "NON_NEGATIVE_INT"]

#: the kinds of value a key can hold
KINDS = ("number", "integer", "string", "boolean", "table", "list", "numbers", "any")


@dataclass(frozen=True, kw_only=True)
class Key:
    """One key of a table.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS` (``number``: a finite int or float, not a boolean; ``integer``: an int, not a
        boolean; ``string``: non-empty text; ``numbers``: a number or a non-empty list of numbers, each checked as
        ``number`` is).
    required : bool
        The key must be present.
    positive : bool
        A number or integer must be > 0.
    minimum : float, optional
        A number or integer must be >= this.
    choices : tuple, optional
        The allowed values.
    """

    kind: str
    required: bool = False
    positive: bool = False
    minimum: float | None = None
    choices: tuple | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown key kind {self.kind!r}")

    def check(self, v, name: str) -> None:
        """Raise :class:`PrctlError` (message starting with ``name``) unless ``v`` fits."""
        k = self.kind
        if k == "numbers":
            if isinstance(v, list):
                if not v:
                    raise PrctlError(f"{name} must be a number or a non-empty list of numbers, got []")
                for i, x in enumerate(v):
                    Key(kind="number", positive=self.positive, minimum=self.minimum).check(x, f"{name}[{i}]")
                return
            k = "number"
        if k in ("number", "integer"):
            ok = not isinstance(v, bool) and (isinstance(v, int) if k == "integer" else isinstance(v, int | float))
            if not ok or (k == "number" and not math.isfinite(v)):
                raise PrctlError(f"{name} must be {'an integer' if k == 'integer' else 'a finite number'}, "
                                 f"got {v!r}")
            if self.positive and v <= 0:
                raise PrctlError(f"{name} must be positive, got {v!r}")
            if self.minimum is not None and v < self.minimum:
                raise PrctlError(f"{name} must be >= {self.minimum:g}, got {v!r}")
        elif k == "string" and (not isinstance(v, str) or not v.strip()):
            raise PrctlError(f"{name} must be a non-empty string, got {v!r}")
        elif k == "boolean" and not isinstance(v, bool):
            raise PrctlError(f"{name} must be true or false, got {v!r}")
        elif k == "table" and not isinstance(v, dict):
            raise PrctlError(f"{name} must be a table, got {v!r}")
        elif k == "list" and not isinstance(v, list):
            raise PrctlError(f"{name} must be a list, got {v!r}")
        if self.choices is not None and v not in self.choices:
            raise PrctlError(f"{name} must be one of {', '.join(map(repr, self.choices))}, got {v!r}")


#: the keys most tables use
ANY, NUMBER, POSITIVE, BOOLEAN = Key(kind="any"), Key(kind="number"), Key(kind="number", positive=True), \
    Key(kind="boolean")
COUNT, NON_NEGATIVE_INT = Key(kind="integer", positive=True), Key(kind="integer", minimum=0)


def check_table(doc, schema: dict[str, Key], where: str, *, open_table: bool = False,
                error: type[PrctlError] = PrctlError) -> dict:
    """Check the table ``doc`` against ``schema``; returns it. ``where`` names it in messages (e.g.
    ``"ship.toml: [loading]"``); ``error`` is the exception class raised."""
    if not isinstance(doc, dict):
        raise error(f"{where} must be a table")
    unknown = sorted(set(doc) - set(schema))
    if unknown and not open_table:
        raise error(f"{where}: unknown key{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}; "
                    f"known: {', '.join(sorted(schema))}")
    for name, key in schema.items():
        if name not in doc:
            if key.required:
                raise error(f"{where}: {name} is missing")
            continue
        try:
            key.check(doc[name], name)
        except PrctlError as exc:
            raise error(f"{where}: {exc}") from None
    return doc


def exactly_one(doc: dict, names: tuple[str, ...], where: str, *, error: type[PrctlError] = PrctlError) -> str:
    """The one of ``names`` present in ``doc`` (an error unless exactly one is)."""
    given = [n for n in names if n in doc]
    if len(given) != 1:
        raise error(f"{where} needs exactly one of {' or '.join(names)}")
    return given[0]
