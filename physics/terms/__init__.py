"""Force terms: each a pure, vectorised function of positions.

Every term exposes the same small interface over its elements (``e`` elements
of ``p`` nodes each):

- ``nodes``: (e, p) int node indices;
- ``energy(x) -> float`` [J];
- ``element_forces(x) -> (e, p, 3)`` [N], the negative gradient of the energy
  with respect to each element node;
- ``element_hessian(x) -> (e, 3p, 3p)`` [N/m], the energy's second derivative;
- ``linear``: True when the Hessian does not depend on x (it is then cached).

``physics.system.System`` scatters element forces with ``np.bincount`` and
assembles the sparse Hessian from a precomputed pattern.
"""

from .axial import Axial
from .bending import ClampBending, VectorBending, bending_from_clamps, bending_from_hinges
from .guides import PlaneGuides
from .links import Links

__all__ = ["Axial", "ClampBending", "VectorBending", "bending_from_hinges", "bending_from_clamps", "Links", "PlaneGuides"]
