"""Materials and cross-sections in SI units.

A :class:`Material` carries Young's modulus ``E`` [Pa], ``density`` [kg/m3] and
an optional bending ``strength`` [Pa]. A :class:`Section` carries the area ``A``
[m2], the second moment of area ``I`` [m4] about the bending axis, and the
distance ``c`` [m] from the neutral axis to the extreme fibre, so that the
bending stress is ``sigma = M c / I``.

The bending model is isotropic (as in the seed's particle-spring tradition):
for a rectangular strip the weak-axis value ``I = b t^3 / 12`` is used, which
is the axis a thin plywood strip bends about.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Linear elastic material.

    E: Young's modulus [Pa]; density [kg/m3]; strength: characteristic bending
    strength [Pa] used for utilisation (optional).
    """

    E: float
    density: float = 0.0
    strength: float | None = None
    name: str = "material"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.E) and self.E > 0):
            raise ValueError(f"material {self.name!r}: E must be a positive finite number, got {self.E}")
        if not (math.isfinite(self.density) and self.density >= 0):
            raise ValueError(f"material {self.name!r}: density must be >= 0, got {self.density}")
        if self.strength is not None and not (math.isfinite(self.strength) and self.strength > 0):
            raise ValueError(f"material {self.name!r}: strength must be positive, got {self.strength}")


@dataclass(frozen=True)
class Section:
    """Cross-section: area A [m2], bending inertia I [m4], extreme fibre c [m]."""

    A: float
    I: float
    c: float
    name: str = "section"

    def __post_init__(self) -> None:
        for field in ("A", "I", "c"):
            value = getattr(self, field)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"section {self.name!r}: {field} must be positive, got {value}")

    @classmethod
    def circle(cls, d: float, name: str = "circle") -> "Section":
        """Solid circle of diameter d [m]: A = pi d^2/4, I = pi d^4/64."""
        _positive(name, d=d)
        return cls(A=math.pi * d**2 / 4, I=math.pi * d**4 / 64, c=d / 2, name=name)

    @classmethod
    def tube(cls, d: float, t: float, name: str = "tube") -> "Section":
        """Circular tube, outer diameter d and wall t [m] (0 < t <= d/2)."""
        _positive(name, d=d, t=t)
        if t > d / 2:
            raise ValueError(f"section {name!r}: wall t={t} exceeds half the diameter d/2={d / 2}")
        di = d - 2 * t
        return cls(A=math.pi * (d**2 - di**2) / 4, I=math.pi * (d**4 - di**4) / 64, c=d / 2, name=name)

    @classmethod
    def rectangle(cls, b: float, t: float, name: str = "rectangle") -> "Section":
        """Rectangle of width b and thickness t [m], bent about its weak axis: I = b t^3/12."""
        _positive(name, b=b, t=t)
        return cls(A=b * t, I=b * t**3 / 12, c=t / 2, name=name)

    @classmethod
    def area_only(cls, A: float, name: str = "cable") -> "Section":
        """Axial-only member (cable, bar) with area A; I and c are nominal."""
        _positive(name, A=A)
        r = math.sqrt(A / math.pi)
        return cls(A=A, I=math.pi * r**4 / 4, c=r, name=name)


def _positive(name: str, **values: float) -> None:
    for key, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"section {name!r}: {key} must be a positive finite length, got {value}")
