"""Calibrated particle-spring-bending physics: arrays in, arrays out.

Public API::

    from physics import (Material, Section, ModelBuilder, Model, Supports, Loads, State, Report,
                         solve, SOLVERS, evaluate, imperfection)

``solve(model, supports, loads, state, settings, method="newton")`` runs one of
the interchangeable solvers in ``SOLVERS`` to equilibrium and returns
``(State, Report)``; ``evaluate`` gives reactions, axial forces, bending
moments and stresses of a state.
"""

from .model import Model, ModelBuilder
from .sections import Material, Section
from .state import Loads, Report, State, Supports
from .solvers import SOLVERS, solve, settings_for
from .solvers.common import DynamicRelaxationSettings, NewtonSettings, Settings, VerletSettings
from .outputs import Results, evaluate, imperfection
from . import closed_form

__all__ = [
    "Material", "Section", "ModelBuilder", "Model", "Supports", "Loads", "State", "Report",
    "solve", "SOLVERS", "settings_for", "Settings", "NewtonSettings", "DynamicRelaxationSettings",
    "VerletSettings", "Results", "evaluate", "imperfection", "closed_form",
]
