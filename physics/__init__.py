"""Calibrated particle-spring-bending physics: arrays in, arrays out (model, force terms, solvers, outputs).
Imports numpy and scipy only (optional sparse solvers aside); never yaml, h5py, sequencer, review or sweeps.

Public API::

    from physics import (Material, Section, ModelBuilder, Model, Supports, Loads, State, Report,
                         solve, SOLVERS, evaluate, imperfection, relax)

``solve(model, supports, loads, state, settings, method="newton")`` runs one of
the interchangeable solvers in ``SOLVERS`` to equilibrium and returns
``(State, Report)``; ``evaluate`` gives reactions, axial forces, bending
moments and stresses of a state; ``relax`` moves rest curvatures towards a
state (creep). Rods given a ``normal`` carry a material frame (bending about
two axes and twist, ``physics.terms.rods``).
"""

from .layout import DofLayout
from .model import Model, ModelBuilder
from .sections import Material, Section
from .state import Loads, Report, State, Status, Supports
from .solvers import SOLVERS, solve, settings_for
from .solvers.common import DynamicRelaxationSettings, NewtonSettings, Settings, VerletSettings
from .outputs import Results, clearance, evaluate, imperfection, linear_response, relax
from .contact import ContactSettings, Obstacle
from .terms import frame_joint_strains
from .linalg import faster_solver_hint


__all__ = [
    "Material", "Section", "ModelBuilder", "Model", "Supports", "Loads", "State", "Report",
    "solve", "SOLVERS", "settings_for", "Settings", "NewtonSettings", "DynamicRelaxationSettings",
    "VerletSettings", "Results", "evaluate", "clearance", "ContactSettings", "Obstacle", "imperfection", "relax", "linear_response",
    "DofLayout", "frame_joint_strains", "Status", "faster_solver_hint",
]
