"""Field types shared by the scenario schema and the stage actions.

``Strict`` models refuse unknown keys (with the closest valid key as a
suggestion). Node selectors are parsed here into small frozen objects and
resolved against a built model in :mod:`sequencer.selectors`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Annotated, Any, Union

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, PlainValidator, model_validator
from pydantic_core import PydanticCustomError

from .errors import suggest

LENGTH_MAX = 1e5
"""|coordinate|, |move| or |length| [m]: 100 km, far beyond any bending-active structure; beyond it,
strains and energies overflow (a move of 1e308 m gave residual 0, strain inf, NaN reactions)."""

Finite = Annotated[float, Field(allow_inf_nan=False)]
Pos = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
def _direction(v: tuple) -> tuple:
    """A direction as given, or rescaled to a largest component of 1 when its size would overflow or
    underflow (|v| of [0, 0, 1e300] is inf, and a normal of that size read as "parallel to the rod")."""
    big = max(abs(c) for c in v)
    if big > 0 and not 1e-100 < big < 1e100:
        return tuple(c / big for c in v)
    return v


Direction = Annotated[Vec3, AfterValidator(_direction)]
"""A direction (normal, tangent, axis): only its sense counts, so any finite size is accepted."""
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
class Pattern:
    """{rods: PATTERN, nodes: PICK, wrap: false, i: SLICE}: the same nodes of every rod a pattern names.

    ``rods`` is a glob over rod names (``strip_*``, ``?`` for one character) or a template with one
    index placeholder ``{i}``, ``{i+1}``, ``{i-2}`` over an array ``NAME_0 .. NAME_{k-1}``; ``nodes`` is
    a Python slice ``"2:-2:2"``, an index ``-1``, ``start``, ``end``, ``mid`` or ``@F`` (default ``":"``,
    every node); ``wrap`` takes ``i + offset`` modulo ``k`` (a closed ring); ``i`` slices the indices
    the template runs over. See :mod:`sequencer.node_selectors` for the resolution.
    """

    rods: str
    nodes: str = ":"
    wrap: bool = False
    i: str | None = None


@dataclass(frozen=True)
class Many:
    """A list of selectors: their nodes in order, duplicates dropped."""

    items: tuple


SELECTOR_HELP = ("a node selector: 'ROD.start', 'ROD.end', 'ROD.3', 'ROD@0.5', a node set or rod name, 'all', "
                 "a rod glob such as 'strip_*.start', {rods: 'strip_*', nodes: '2:-2:2'}, "
                 "{rods: 'strip_{i+1}', nodes: -1, wrap: true}, "
                 "{near: [x, y, z], tol: 0.001}, {box: [[x0, y0, z0], [x1, y1, z1]]} or a list of these")

PATTERN_KEYS = ("rods", "nodes", "wrap", "i")

_NAME_CHARS = re.compile(r"^[A-Za-z0-9_\-*?\[\]!]+$")
_GLOB_CHARS = "*?["
_TEMPLATE = re.compile(r"\{\s*i\s*(?:(?P<sign>[+-])\s*(?P<off>\d+)\s*)?\}")
_SLICE_PART = r"\s*(-?\d+)?\s*"
_SLICE = re.compile(rf"^{_SLICE_PART}:{_SLICE_PART}(?::{_SLICE_PART})?$")
_INDEX = re.compile(r"^\s*[-+]?\d+\s*$")


def _err(msg: str, **ctx) -> PydanticCustomError:
    """A selector error; ``msg`` is formatted here with str.format (so '{t!r}' and '{{i}}' work)."""
    return PydanticCustomError("selector", msg.format(**ctx))


def parse_slice(text: str, what: str) -> slice | int:
    """'2:-2:2' -> slice(2, -2, 2), '-1' -> -1; PydanticCustomError naming ``what`` otherwise."""
    if _INDEX.match(text):
        return int(text)
    m = _SLICE.match(text)
    if m is None:
        raise _err("{what}: {t!r} is neither an index (-1) nor a slice START:STOP:STEP of whole numbers "
                   "(e.g. '2:-2:2', '::4', '1:')", what=what, t=text)
    a, b, c = (int(g) if g is not None else None for g in m.groups())
    if c == 0:
        raise _err("{what}: {t!r}: the slice step must not be zero", what=what, t=text)
    return slice(a, b, c)


def parse_pick(text: str):
    """The ``nodes`` of a pattern: ('slice', slice) | ('index', k) | ('part', 'start'|'end'|'mid') | ('frac', f)."""
    t = text.strip()
    if t in ("start", "end", "mid"):
        return "part", t
    if t.startswith("@"):
        try:
            f = float(t[1:])
        except ValueError:
            raise _err("nodes: {t!r}: the arclength fraction after '@' must be a number", t=t) from None
        if not (math.isfinite(f) and 0.0 <= f <= 1.0):
            raise _err("nodes: {t!r}: the arclength fraction must be between 0 and 1", t=t)
        return "frac", f
    k = parse_slice(t, "nodes")
    return ("index", k) if isinstance(k, int) else ("slice", k)


def parse_rod_pattern(text: str):
    """('glob', text) | ('name', text) | ('template', prefix, offset, suffix) for a pattern's ``rods``."""
    t = text.strip()
    found = list(_TEMPLATE.finditer(t))
    if len(found) > 1:
        raise _err("rods: {t!r} has {n} index placeholders; a template has exactly one ({{i}}, {{i+1}}, {{i-1}}, ...)",
                   t=t, n=len(found))
    if found:
        m = found[0]
        prefix, suffix = t[:m.start()], t[m.end():]
        off = int(m["off"] or 0) * (-1 if m["sign"] == "-" else 1)
        for part in (prefix, suffix):
            if part and not _NAME_CHARS.match(part) or any(c in part for c in _GLOB_CHARS + "]!"):
                raise _err("rods: {t!r}: a template names rods with letters, digits, '_' and '-' around one "
                           "placeholder {{i}} or {{i+K}} (no '*', '?' or '[...]' in a template)", t=t)
        if not prefix:
            raise _err("rods: {t!r}: a template needs the array's name before the placeholder, "
                       "e.g. 'strip_{{i}}'", t=t)
        return "template", prefix, off, suffix
    if "{" in t or "}" in t:
        raise _err("rods: {t!r}: a placeholder is written {{i}}, {{i+1}} or {{i-1}}", t=t)
    if not t or not _NAME_CHARS.match(t):
        raise _err("rods: {t!r} is not a rod name or pattern (letters, digits, '_', '-', and '*', '?', "
                   "'[...]' as in a shell glob)", t=t)
    return ("glob", t) if any(c in t for c in _GLOB_CHARS) else ("name", t)


def _parse_pattern(v: dict) -> Pattern:
    bad = [k for k in v if k not in PATTERN_KEYS]
    if bad:
        k = str(bad[0])
        raise _err("unknown key {k!r} in a rod pattern{hint} (valid keys: {valid})", k=k,
                   hint=suggest(k, PATTERN_KEYS), valid=", ".join(PATTERN_KEYS))
    rods = v["rods"]
    if not isinstance(rods, str):
        raise _err("rods: expected a rod name or pattern such as 'strip_*' or 'strip_{{i+1}}', got {v!r}", v=rods)
    kind = parse_rod_pattern(rods)
    nodes = v.get("nodes", ":")
    if isinstance(nodes, bool) or not isinstance(nodes, (int, str)):
        raise _err("nodes: expected a slice such as '2:-2:2', an index such as -1, start, end, mid or '@0.5', "
                   "got {v!r}", v=nodes)
    nodes = str(nodes).strip()
    parse_pick(nodes)
    wrap = v.get("wrap", False)
    if not isinstance(wrap, bool):
        raise _err("wrap: expected true or false, got {v!r}", v=wrap)
    i = v.get("i")
    if i is not None:
        if isinstance(i, bool) or not isinstance(i, (int, str)):
            raise _err("i: expected a slice of the array's indices such as ':-1' or '::2', got {v!r}", v=i)
        i = str(i).strip()
        parse_slice(i, "i")
    if kind[0] != "template" and (wrap or i is not None):
        raise _err("{k}: only a template with an index placeholder (rods: 'strip_{{i+1}}') takes "
                   "'wrap' or 'i'; {t!r} has none", k="wrap" if wrap else "i", t=rods)
    return Pattern(rods.strip(), nodes, wrap, i)


def _finite(x: float | int) -> bool:
    """math.isfinite that is False for an integer too large for a float (instead of OverflowError)."""
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _short(v: Any, n: int = 60) -> str:
    """repr(v), cut to about n characters (a 400-digit number, a long list)."""
    r = repr(v)
    return r if len(r) <= n else r[: n - 20] + f"... ({len(r)} characters)"


def _vec(v: Any, what: str) -> tuple[float, float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise _err("{what} must be a list of 3 numbers, got {v}", what=what, v=_short(v))
    if any(isinstance(c, bool) for c in v):
        raise _err("{what} must be 3 numbers, got [{v}] (a boolean is not a number)", what=what,
                   v=", ".join(str(c).lower() if isinstance(c, bool) else _short(c, 20) for c in v))
    try:
        out = tuple(float(c) for c in v)
    except (TypeError, ValueError):
        raise _err("{what} must be 3 numbers, got {v}", what=what, v=_short(v)) from None
    except OverflowError:  # an integer of hundreds of digits
        raise _err("{what} must be finite numbers, got an integer too large for a float", what=what) from None
    if not all(math.isfinite(c) for c in out):
        raise _err("{what} must be finite (no NaN or inf), got {v!r}", what=what, v=v)
    if what == "near" and not all(abs(c) <= LENGTH_MAX for c in out):  # a distance to it must not overflow
        raise _err("{what}: {c:g} m is outside the plausible range |value| <= {m:g} m", what=what,
                   c=max(out, key=abs), m=LENGTH_MAX)
    return out  # type: ignore[return-value]


def _number(x: Any) -> float | None:
    """x as a finite float (numbers, and numeric strings as YAML 1.1 reads '1.0e308'), else None."""
    if isinstance(x, bool) or not isinstance(x, (int, float, str)):
        return None
    try:
        f = float(x)
    except (ValueError, OverflowError):
        return None
    return f if math.isfinite(f) else None


def parse_selector(v: Any, _top: bool = True):
    if isinstance(v, (Named, Near, Box, Many, Pattern)):
        return v
    if isinstance(v, str):
        if not v.strip():
            raise PydanticCustomError("selector", "empty node selector; expected {h}", {"h": SELECTOR_HELP})
        return Named(v.strip())
    if isinstance(v, dict):
        keys = set(v)
        if keys and keys <= {"near", "tol"} and "near" in keys:
            tol = _number(v.get("tol", 1e-3))
            if tol is None or not 0 < tol <= LENGTH_MAX:
                raise _err("near: tol must be a number of metres, 0 < tol <= {m:g}, got {t}", m=LENGTH_MAX,
                           t=_short(v.get("tol")))
            return Near(_vec(v["near"], "near"), tol)
        if keys == {"box"}:
            b = v["box"]
            if not isinstance(b, (list, tuple)) or len(b) != 2:
                raise PydanticCustomError("selector", "box must be [[xmin, ymin, zmin], [xmax, ymax, zmax]]", {})
            lo, hi = _vec(b[0], "box min corner"), _vec(b[1], "box max corner")
            if any(a > c for a, c in zip(lo, hi)):
                raise PydanticCustomError("selector", "box min corner {lo} exceeds max corner {hi}",
                                          {"lo": list(lo), "hi": list(hi)})
            return Box(lo, hi)
        if "rods" in keys:
            return _parse_pattern(v)
        key = next(iter(keys), "")
        raise _err("unknown selector key {k!r}{hint}; expected {h}", k=key,
                   hint=suggest(str(key), ["near", "tol", "box", *PATTERN_KEYS]), h=SELECTOR_HELP)
    if isinstance(v, list) and _top:
        if not v:
            raise PydanticCustomError("selector", "empty list of node selectors", {})
        return Many(tuple(parse_selector(x, _top=False) for x in v))
    raise _err("expected {h}, got {v}", h=SELECTOR_HELP, v=_short(v))


def _serialize_selector(s) -> Any:
    if isinstance(s, Named):
        return s.text
    if isinstance(s, Near):
        return {"near": list(s.point), "tol": s.tol}
    if isinstance(s, Box):
        return {"box": [list(s.lo), list(s.hi)]}
    if isinstance(s, Pattern):
        out: dict[str, Any] = {"rods": s.rods}
        if s.nodes != ":":
            out["nodes"] = s.nodes
        if s.wrap:
            out["wrap"] = True
        if s.i is not None:
            out["i"] = s.i
        return out
    return [_serialize_selector(x) for x in s.items]


Selector = Annotated[Union[Named, Near, Box, Many, Pattern], PlainValidator(parse_selector)]
"""A node selector (see SELECTOR_HELP)."""

__all__ = ["Finite", "Pos", "NonNeg", "Vec3", "Direction", "Name", "Strict", "Selector", "Named", "Near", "Box", "Many", "Pattern",
           "SELECTOR_HELP", "parse_selector", "BeforeValidator"]
