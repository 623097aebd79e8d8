"""Interchangeable solvers with one call shape.

``solve(model, supports, loads, state, settings) -> (State, Report)``:

- ``newton``: static Newton, sparse Hessian (the default: no dynamics asked for);
- ``dynamic_relaxation``: kinetic damping with Barnes's fictitious masses;
- ``verlet``: damped Verlet with the real masses, the seed's method (baseline);
- ``arclength``: arc-length continuation of a load change (Riks), through limit points.
"""

from __future__ import annotations

from . import arclength, dynamic_relaxation, newton, verlet
from .arclength import ArcLengthSettings
from .common import DynamicRelaxationSettings, NewtonSettings, Settings, VerletSettings

SOLVERS = {
    "newton": (newton.solve, NewtonSettings),
    "dynamic_relaxation": (dynamic_relaxation.solve, DynamicRelaxationSettings),
    "verlet": (verlet.solve, VerletSettings),
    "arclength": (arclength.solve, ArcLengthSettings),
}


def settings_for(method: str, **overrides) -> Settings:
    """Default settings of ``method`` with the given fields overridden."""
    if method not in SOLVERS:
        raise KeyError(f"unknown solver {method!r}; choose from {sorted(SOLVERS)}")
    return SOLVERS[method][1](**overrides)


def solve(model, supports, loads, state=None, settings: Settings | None = None, method: str = "newton"):
    """Run ``method`` to equilibrium; returns (State, Report)."""
    if method not in SOLVERS:
        raise KeyError(f"unknown solver {method!r}; choose from {sorted(SOLVERS)}")
    fn, cls = SOLVERS[method]
    if settings is not None and not isinstance(settings, cls):
        raise TypeError(f"solver {method!r} takes {cls.__name__}, got {type(settings).__name__}")
    if method != "newton" and getattr(model, "contact", None) is not None:
        # contact needs a line search filtered by collision detection: Newton's. The other solvers run the
        # scene without it (bodies may pass through each other; physics.clearance tells)
        from dataclasses import replace

        state_out, report = fn(replace(model, contact=None), supports, loads, state, settings or cls())
        if model.rod_count and model.contact.enabled:
            report.warnings.append(f"contact does not act in {method} (newton only): bodies may pass through "
                                   f"each other; the stage's clearance says whether they did")
        return state_out, report
    return fn(model, supports, loads, state, settings or cls())
