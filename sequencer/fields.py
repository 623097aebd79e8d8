"""Field types shared by the scenario schema and the stage actions.

``Strict`` models refuse unknown keys (with the closest valid key as a
suggestion). Node selectors are parsed here into small frozen objects and
resolved against a built model in :mod:`sequencer.selectors`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, PlainValidator, model_validator
from pydantic_core import PydanticCustomError

from .errors import suggest

Finite = Annotated[float, Field(allow_inf_nan=False)]
Pos = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$", max_length=64)]
"""A name: letters, digits, '_' and '-', not starting with a digit ('.' and '@' belong to selectors)."""


class Strict(BaseModel):
    """A scenario mapping: unknown keys refused with the closest valid key."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            valid = [f.alias or name for name, f in cls.model_fields.items()]
            bad = [k for k in data if k not in valid]
            if bad:
                k = bad[0]
                raise PydanticCustomError(
                    "unknown_key", "unknown key {key}{hint} (valid keys: {valid})",
                    {"key": repr(str(k)), "hint": suggest(str(k), valid), "valid": ", ".join(valid)})
        return data


# ---------------------------------------------------------------- selectors
@dataclass(frozen=True)
class Named:
    """'NAME' (a node set or a whole rod), 'ROD.start', 'ROD.end', 'ROD.K' (index), 'ROD@F' (arclength fraction), 'all'."""

    text: str


@dataclass(frozen=True)
class Near:
    """{near: [x, y, z], tol: 0.001}: the node nearest the point, refused when farther than tol [m]."""

    point: tuple[float, float, float]
    tol: float


@dataclass(frozen=True)
class Box:
    """{box: [[xmin, ymin, zmin], [xmax, ymax, zmax]]}: every node inside the box (bounds included)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]


@dataclass(frozen=True)
class Many:
    """A list of selectors: their nodes in order, duplicates dropped."""

    items: tuple


SELECTOR_HELP = ("a node selector: 'ROD.start', 'ROD.end', 'ROD.3', 'ROD@0.5', a node set or rod name, 'all', "
                 "{near: [x, y, z], tol: 0.001}, {box: [[x0, y0, z0], [x1, y1, z1]]} or a list of these")


def _vec(v: Any, what: str) -> tuple[float, float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise PydanticCustomError("selector", "{what} must be a list of 3 numbers, got {v!r}", {"what": what, "v": v})
    try:
        out = tuple(float(c) for c in v)
    except (TypeError, ValueError):
        raise PydanticCustomError("selector", "{what} must be 3 numbers, got {v!r}", {"what": what, "v": v}) from None
    if not all(math.isfinite(c) for c in out):
        raise PydanticCustomError("selector", "{what} must be finite (no NaN or inf), got {v!r}",
                                  {"what": what, "v": v})
    return out  # type: ignore[return-value]


def parse_selector(v: Any, _top: bool = True):
    if isinstance(v, (Named, Near, Box, Many)):
        return v
    if isinstance(v, str):
        if not v.strip():
            raise PydanticCustomError("selector", "empty node selector; expected {h}", {"h": SELECTOR_HELP})
        return Named(v.strip())
    if isinstance(v, dict):
        keys = set(v)
        if keys and keys <= {"near", "tol"} and "near" in keys:
            tol = v.get("tol", 1e-3)
            if not isinstance(tol, (int, float)) or isinstance(tol, bool) or not (math.isfinite(tol) and tol > 0):
                raise PydanticCustomError("selector", "near: tol must be a positive number [m], got {t!r}", {"t": tol})
            return Near(_vec(v["near"], "near"), float(tol))
        if keys == {"box"}:
            b = v["box"]
            if not isinstance(b, (list, tuple)) or len(b) != 2:
                raise PydanticCustomError("selector", "box must be [[xmin, ymin, zmin], [xmax, ymax, zmax]]", {})
            lo, hi = _vec(b[0], "box min corner"), _vec(b[1], "box max corner")
            if any(a > c for a, c in zip(lo, hi)):
                raise PydanticCustomError("selector", "box min corner {lo} exceeds max corner {hi}",
                                          {"lo": list(lo), "hi": list(hi)})
            return Box(lo, hi)
        key = next(iter(keys), "")
        raise PydanticCustomError("selector", "unknown selector key {k!r}{hint}; expected {h}",
                                  {"k": key, "hint": suggest(str(key), ["near", "tol", "box"]), "h": SELECTOR_HELP})
    if isinstance(v, list) and _top:
        if not v:
            raise PydanticCustomError("selector", "empty list of node selectors", {})
        return Many(tuple(parse_selector(x, _top=False) for x in v))
    raise PydanticCustomError("selector", "expected {h}, got {v!r}", {"h": SELECTOR_HELP, "v": v})


def _serialize_selector(s) -> Any:
    if isinstance(s, Named):
        return s.text
    if isinstance(s, Near):
        return {"near": list(s.point), "tol": s.tol}
    if isinstance(s, Box):
        return {"box": [list(s.lo), list(s.hi)]}
    return [_serialize_selector(x) for x in s.items]


Selector = Annotated[Union[Named, Near, Box, Many], PlainValidator(parse_selector)]
"""A node selector (see SELECTOR_HELP)."""

__all__ = ["Finite", "Pos", "NonNeg", "Vec3", "Name", "Strict", "Selector", "Named", "Near", "Box", "Many",
           "SELECTOR_HELP", "parse_selector", "BeforeValidator"]
