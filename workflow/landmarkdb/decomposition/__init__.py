"""Region decomposition of a world into landmark regions ([D0] Ch. 3–5, SPEC §1–2).

Pure functions on :class:`landmarkdb.world.World`; no I/O.

* :func:`decompose` with ``ALGORITHMS`` "A.1", "A.2", "A.3" (grow from seeds, ``growing``),
  "B.1", "B.2", "C" (shrink until k features, ``shrinking``), redundancy elimination
  (``redundancy``) and δ: bounded holes (default; every connected uncovered patch ≤ δ poses,
  ``holes``) or the thesis's hole rule (``holes="thesis"``, ``_cover.accept``).
* The ε reduction (``reduction``): :func:`shrink_visibility`, :func:`expand_regions`,
  :func:`shrink_regions`.
* Bookkeeping for checks and other solvers: :func:`k_coverable`, :func:`coverage`,
  :func:`check_decomposition`, :func:`hole_components`, :func:`largest_hole`, and the set primitives of ``incidence`` (feature areas, common
  features, connected components).

Disconnected feature intersections in B.x and C keep the component with most unassigned poses
(see ``shrinking``); A.x regions are connected by construction. Random ties use priorities drawn
once per run from the caller's ``numpy.random.Generator``.

The loops are numba kernels cached on disk (``__pycache__/*.nbi, *.nbc``; a fresh checkout compiles
them once, ~25 s). numba only notices edits to a cached function's own file: after editing
``_kernels.py`` or ``_cover.py``, delete those cache files or callers in other modules keep the
old code.
"""

from .check import check_decomposition
from .coverage import coverage, k_coverable
from .driver import ALGORITHMS, Algorithm, decompose, expand
from .holes import HOLE_MODES, bound_holes, hole_components, largest_hole
from .incidence import Incidence, area, common_features, components
from .params import SolverParams
from .reduction import eps_covered, expand_regions, shrink_regions, shrink_visibility
from .redundancy import eliminate_redundant

__all__ = [
    "ALGORITHMS", "Algorithm", "HOLE_MODES", "Incidence", "SolverParams", "area", "bound_holes",
    "check_decomposition", "common_features", "components", "coverage", "decompose",
    "eliminate_redundant", "eps_covered", "expand", "expand_regions", "hole_components",
    "k_coverable", "largest_hole", "shrink_regions", "shrink_visibility",
]
