"""The public entry point: ε-MORDP through the 0-MORDP reduction (SPEC §1.8).

``decompose`` shrinks the visibility sets (SHRINK_VIS), runs one registered 0-MORDP algorithm on
the reduced instance, removes redundant regions there (plain coverage is the right test on the
0-instance; running it after B.2 is harmless and removes nothing, B.2 being already minimal), then
dilates every region by ε (EXPAND_REGION).

``holes`` chooses what δ means (``holes``): "bounded" (default) runs the algorithm with the
thesis's rule at δ and then bounds every connected hole to ≤ δ poses (``holes.bound_holes``: repair,
then prune); the result's
``holes`` are those components (on the original instance) and ``hole_features`` is empty.
"thesis" applies the thesis's ACCEPT rule at δ; hole groups found on the reduced instance are kept
for the poses that the expanded regions still leave without an ε-ball inside a region.

``ALGORITHMS`` maps a name to ``fn(world, k, delta, rng, params) -> Decomposition`` solving the
0-instance ``world``; ``params`` (``SolverParams``) carries the algorithm-specific parameters (C's
``phi``), so that ``decompose`` runs every algorithm through the registry. Other solvers (e.g. an
exact MILP) can be registered beside the thesis's six.

``improve`` (``colgen.ColgenParams``, config.yaml ``decomposition.improve``) adds our improvement
phase to the algorithms of ``IMPROVED`` with bounded holes: price and branch on the original
instance (``colgen``), whose result replaces the decomposition only when it has fewer regions and
every hole ≤ δ. None (the default for direct calls) leaves the algorithm's own result.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np

from ..errors import InputError
from ..world import Decomposition, World
from .colgen import ColgenParams, improve as improve_by_colgen
from .growing import grow
from .holes import bound_holes, check_holes, hole_components
from .ours import sc_ls
from .params import SolverParams, as_rng, check_delta, check_eps, check_k, check_phi
from .reduction import eps_covered, expand_regions, shrink_visibility
from .redundancy import eliminate_redundant
from .shrinking import shrink_b, shrink_c

Algorithm = Callable[[World, int, int, np.random.Generator, SolverParams], Decomposition]


def _without_params(solve: Callable[[World, int, int, np.random.Generator], Decomposition]) -> Algorithm:
    """A registry entry for a solver that reads none of the ``SolverParams``."""
    return lambda world, k, delta, rng, params: solve(world, k, delta, rng)


ALGORITHMS: dict[str, Algorithm] = {
    "A.1": _without_params(partial(grow, rule="A.1")),
    "A.2": _without_params(partial(grow, rule="A.2")),
    "A.3": _without_params(partial(grow, rule="A.3")),
    "B.1": _without_params(partial(shrink_b, purge=False)),
    "B.2": _without_params(partial(shrink_b, purge=True)),
    "C": lambda world, k, delta, rng, params: shrink_c(world, k, delta, rng, phi=params.phi),
    "SC+LS": _without_params(sc_ls),  # ours, not the thesis's (see ``ours``)
}

IMPROVED = ("SC+LS",)  # algorithms that get the improvement phase when ``improve`` is given


def decompose(
    world: World,
    algorithm: str,
    k: int,
    eps: int = 0,
    delta: int = 0,
    rng: np.random.Generator | int | None = None,
    phi: float = 0.85,
    holes: str = "bounded",
    improve: ColgenParams | None = None,
) -> Decomposition:
    """An ε-overlapping decomposition of the k-coverable poses with k-feature landmarks.

    ``rng`` breaks ties (a Generator, a seed, or None for seed 0); ``phi`` is checked for every
    algorithm and used by "C" only; ``holes`` is "bounded" or "thesis"; ``improve`` the limits of the
    improvement phase of ``IMPROVED`` algorithms with bounded holes (module docstring).
    """
    if algorithm not in ALGORITHMS:
        raise InputError("algorithm", f"unknown {algorithm!r}; choose from {', '.join(ALGORITHMS)}")
    k, eps, delta = check_k(k), check_eps(eps), check_delta(delta)
    solve = partial(ALGORITHMS[algorithm], params=SolverParams(phi=check_phi(phi)))
    holes = check_holes(holes)
    rng = as_rng(rng)
    reduced = shrink_visibility(world, eps)
    if holes == "thesis":
        return expand(world, eliminate_redundant(solve(reduced, k, delta, rng), world.n_poses), eps)
    dec = bound_holes(reduced, eliminate_redundant(solve(reduced, k, delta, rng), world.n_poses),
                      k, delta, rng)
    dec = expand(world, Decomposition(dec.regions, dec.features), eps)
    if improve is not None and algorithm in IMPROVED:
        dec = improve_by_colgen(world, k, eps, delta, dec, improve)[0]
    return Decomposition(dec.regions, dec.features, hole_components(world, dec.regions, k, eps), [])


def expand(world: World, decomposition: Decomposition, eps: int) -> Decomposition:
    """Map a 0-solution of the reduced instance back to the original (Theorem 4.2)."""
    if eps == 0:
        return decomposition
    regions = expand_regions(world, decomposition.regions, eps)
    if not decomposition.holes:
        return Decomposition(regions, decomposition.features)
    still_open = ~eps_covered(world, regions, eps)
    holes, hole_features = [], []
    for h, lm in zip(decomposition.holes, decomposition.hole_features):
        h = h[still_open[h]]
        if len(h):
            holes.append(h)
            hole_features.append(lm)
    return Decomposition(regions, decomposition.features, holes, hole_features)
