"""Resolve node selectors against the built geometry.

Selectors always refer to the geometry **as built** (``node_position0`` and
the rods' node order), never to a deformed state: what a selector picks is
known before anything is solved, so every selector is checked at load time.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from physics import Model

from .errors import FieldError, unknown
from .fields import Box, Many, Near

_ROD_PART = re.compile(r"^(?P<rod>[A-Za-z_][A-Za-z0-9_\-]*)(?:\.(?P<part>start|end|mid|-?\d+)|@(?P<frac>[-+0-9.eE]+))$")


@dataclass
class Resolver:
    """Turns selectors into (k,) node index arrays; errors are FieldError with the given field."""

    model: Model
    sets: dict[str, np.ndarray] = field(default_factory=dict)

    def names(self) -> list[str]:
        return list(self.model.rod_names) + list(self.sets) + ["all"]

    def nodes(self, sel, fieldname: str | tuple = ()) -> np.ndarray:
        out = self._resolve(sel, fieldname)
        if out.size == 0:
            raise FieldError(fieldname, f"selector {_show(sel)} matches no node")
        return out

    def node(self, sel, fieldname: str | tuple = ()) -> int:
        out = self.nodes(sel, fieldname)
        if out.size != 1:
            raise FieldError(fieldname, f"selector {_show(sel)} must pick exactly one node, it picks {out.size}")
        return int(out[0])

    def _resolve(self, sel, fieldname) -> np.ndarray:
        x0 = self.model.node_position0
        if isinstance(sel, Many):
            parts = [self._resolve(s, fieldname) for s in sel.items]
            for s, p in zip(sel.items, parts):
                if p.size == 0:
                    raise FieldError(fieldname, f"selector {_show(s)} matches no node")
            allp = np.concatenate(parts)
            _, first = np.unique(allp, return_index=True)
            return allp[np.sort(first)]
        if isinstance(sel, Near):
            d = np.linalg.norm(x0 - np.asarray(sel.point), axis=1)
            i = int(np.argmin(d))
            if d[i] > sel.tol:
                raise FieldError(fieldname, f"no node within tol={sel.tol:g} m of {list(sel.point)} "
                                            f"(the nearest, node {i} at {x0[i].round(6).tolist()}, is {d[i]:.4g} m away)")
            return np.array([i], np.int64)
        if isinstance(sel, Box):
            inside = np.all((x0 >= np.asarray(sel.lo)) & (x0 <= np.asarray(sel.hi)), axis=1)
            return np.flatnonzero(inside).astype(np.int64)
        text = sel.text
        if text == "all":
            return np.arange(self.model.node_count, dtype=np.int64)
        if text in self.sets:
            return self.sets[text]
        if text in self.model.rod_names:
            return self.model.rod_node_list[self.model.rod_names.index(text)]
        m = _ROD_PART.match(text)
        if m is None:
            raise FieldError(fieldname, unknown("rod or node set", text, self.names()))
        rod = m["rod"]
        if rod not in self.model.rod_names:
            raise FieldError(fieldname, unknown("rod", rod, self.model.rod_names) + f" in selector {text!r}")
        nodes = self.model.rod_node_list[self.model.rod_names.index(rod)]
        part, frac = m["part"], m["frac"]
        if part == "start":
            return nodes[:1]
        if part == "end":
            return nodes[-1:]
        if part == "mid":
            frac = "0.5"
        if frac is None:
            k = int(part)
            if not -len(nodes) <= k < len(nodes):
                raise FieldError(fieldname, f"rod {rod!r} has {len(nodes)} nodes (0..{len(nodes) - 1}); "
                                            f"index {k} is out of range")
            return nodes[k:k + 1] if k != -1 else nodes[-1:]
        try:
            f = float(frac)
        except ValueError:
            raise FieldError(fieldname, f"{text!r}: the arclength fraction after '@' must be a number") from None
        if not 0.0 <= f <= 1.0:
            raise FieldError(fieldname, f"{text!r}: the arclength fraction must be between 0 and 1")
        seg = np.linalg.norm(np.diff(x0[nodes], axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        return nodes[[int(np.argmin(np.abs(s - f * s[-1])))]]


def _show(sel) -> str:
    from .fields import _serialize_selector
    return repr(_serialize_selector(sel))
