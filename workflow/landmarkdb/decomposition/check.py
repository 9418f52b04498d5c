"""Verify every invariant of an ε-overlapping decomposition with landmarks (SPEC §1.2–1.4, §2.7).

:func:`check_decomposition` returns a list of problems (empty = valid):

1. regions and landmarks pair up; every region is a non-empty, sorted, duplicate-free set of pose
   ids; every landmark is k sorted, distinct feature ids;
2. every region induces a connected subgraph of G;
3. every landmark feature is visible (original instance) from every pose of its region, hence
   |common(R_i)| ≥ |L_i| = k;
4. ε-overlap: every k-coverable pose v (|F̃_v| ≥ k on the ε-reduced instance) has N_ε(v) inside
   one region, unless v is a *permitted hole*.

Holes ``"bounded"`` (the default, ``holes``): every connected component of the uncovered k-coverable
poses has at most δ poses, and ``Decomposition.holes`` lists exactly those components (with no
``hole_features``; an empty list is not checked). A violation names the largest hole.

Holes ``"thesis"``: the δ rule is a procedure, not a bound on hole size: hole groups from different
rejected candidates can adjoin into large uncovered patches. What the procedure does guarantee,
and what is checked, is a certificate per group, stored in ``Decomposition.holes`` and
``hole_features``: each uncovered k-coverable pose is listed in exactly one group; a group holds
1..δ poses, all uncovered and k-coverable; and the group lies inside one connected component of
G[{v : L_j ⊆ F̃_v}] for its k features L_j, i.e. inside a valid candidate region that would have
covered at most δ then-unassigned poses. With δ = 0 no hole is permitted: the cover is complete.
"""

from __future__ import annotations

import numpy as np

from ..world import Decomposition, World
from . import _kernels
from .incidence import (Incidence, area, canonical_adjacency, canonical_visibility, components,
                        flatten)
from .holes import check_holes
from .params import check_delta, check_eps, check_k
from .reduction import eps_covered, shrink_visibility

_EXAMPLES = 5


def _summary(what: str, ids: list) -> str:
    shown = ", ".join(str(i) for i in ids[:_EXAMPLES])
    more = f" (and {len(ids) - _EXAMPLES} more)" if len(ids) > _EXAMPLES else ""
    return f"{len(ids)} {what}: {shown}{more}"


def _id_array_problem(a: np.ndarray, bound: int, size: int | None) -> str | None:
    a = np.asarray(a)
    if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer):
        return "not a 1-D integer array"
    if size is not None and len(a) != size:
        return f"has {len(a)} entries, expected {size}"
    if len(a) == 0:
        return "is empty"
    if a[0] < 0 or a[-1] >= bound or (len(a) > 1 and np.any(np.diff(a) <= 0)):
        return f"is not sorted, duplicate-free ids in [0, {bound})"
    return None


def _structure(dec: Decomposition, k: int, n: int, m: int, thesis: bool) -> list[str]:
    errors: list[str] = []
    if len(dec.regions) != len(dec.features):
        return [f"{len(dec.regions)} regions but {len(dec.features)} landmarks"]
    if thesis and len(dec.holes) != len(dec.hole_features):
        return [f"{len(dec.holes)} hole groups but {len(dec.hole_features)} hole landmarks"]
    for kind, arrays, bound, size in (
        ("region", dec.regions, n, None), ("landmark", dec.features, m, k),
        ("hole group", dec.holes, n, None), ("hole landmark", dec.hole_features, m, k),
    ):
        bad: dict[str, list[int]] = {}
        for i, a in enumerate(arrays):
            problem = _id_array_problem(a, bound, size)
            if problem:
                bad.setdefault(problem, []).append(i)
        errors += [_summary(f"{kind}s {problem}", ids) for problem, ids in bad.items()]
    return errors


def check_decomposition(
    world: World, decomposition: Decomposition, k: int, eps: int = 0, delta: int = 0,
    holes: str = "bounded",
) -> list[str]:
    """Problems with ``decomposition`` as a k-landmark, ε-overlapping solution whose holes obey
    δ in the sense of ``holes`` ("bounded" or "thesis", module docstring)."""
    k, eps, delta = check_k(k), check_eps(eps), check_delta(delta)
    holes = check_holes(holes)
    n, m = world.n_poses, world.n_features
    dec = decomposition
    errors = _structure(dec, k, n, m, holes == "thesis")
    if errors:
        return errors
    adj = canonical_adjacency(world)
    vis = canonical_visibility(world)
    adj_ptr, adj_idx = adj.indptr.astype(np.int64), adj.indices.astype(np.int32)
    vis_ptr, vis_idx = vis.indptr.astype(np.int64), vis.indices.astype(np.int32)
    if dec.regions:
        ptr, flat = flatten(dec.regions)
        ok = _kernels.regions_connected(ptr, flat, adj_ptr, adj_idx, n)
        if not ok.all():
            errors.append(_summary("regions not connected in G", np.flatnonzero(~ok).tolist()))
        f_ptr, f_flat = flatten(dec.features)
        blind = _kernels.regions_see(ptr, flat, f_ptr, f_flat, vis_ptr, vis_idx)
        if blind.any():
            ids = np.flatnonzero(blind).tolist()
            errors.append(_summary("regions with poses that miss a landmark feature "
                                   "(region: poses)", [f"{i}: {blind[i]}" for i in ids]))
    reduced = shrink_visibility(world, eps)
    need = np.diff(canonical_visibility(reduced).indptr) >= k
    uncovered = need & ~eps_covered(world, list(dec.regions), eps)
    if holes == "thesis":
        return errors + _check_holes(reduced, dec, uncovered, delta)
    return errors + _check_bounded(reduced, dec, uncovered, delta)


def _check_bounded(reduced: World, dec: Decomposition, uncovered: np.ndarray,
                   delta: int) -> list[str]:
    errors: list[str] = []
    parts = components(Incidence.from_world(reduced), np.flatnonzero(uncovered))
    big = [len(c) for c in parts if len(c) > delta]
    if big:
        errors.append(f"{sum(big)} k-coverable poses not ε-covered by any region lie in holes "
                      f"(connected uncovered patches) larger than delta={delta}: {len(big)} "
                      f"holes, the largest has {max(big)} poses")
    if dec.hole_features:
        errors.append("bounded holes carry no hole landmarks, got "
                      f"{len(dec.hole_features)}")
    listed = sorted(h.tolist() for h in dec.holes)
    if listed and listed != sorted(c.tolist() for c in parts):
        errors.append(f"the {len(dec.holes)} listed holes are not the {len(parts)} connected "
                      "components of the uncovered k-coverable poses")
    return errors


def _check_holes(reduced: World, dec: Decomposition, uncovered: np.ndarray,
                 delta: int) -> list[str]:
    errors: list[str] = []
    listed = np.zeros(len(uncovered), dtype=np.int64)
    for h in dec.holes:
        listed[np.asarray(h, dtype=np.int64)] += 1
    missing = np.flatnonzero(uncovered & (listed == 0))
    if len(missing):
        errors.append(_summary("k-coverable poses not ε-covered by any region and not a "
                               "permitted hole", missing.tolist()))
    twice = np.flatnonzero(listed > 1)
    if len(twice):
        errors.append(_summary("poses listed in more than one hole group", twice.tolist()))
    wrong = np.flatnonzero((listed > 0) & ~uncovered)
    if len(wrong):
        errors.append(_summary("hole poses that are covered or not k-coverable", wrong.tolist()))
    big = [j for j, h in enumerate(dec.holes) if len(h) > delta]
    if big:
        errors.append(_summary(f"hole groups larger than delta={delta}", big))
    if dec.holes:
        inc = Incidence.from_world(reduced)
        bad = []
        for j, (h, lm) in enumerate(zip(dec.holes, dec.hole_features)):
            inside = area(inc, lm)
            parts = components(inc, inside) if len(inside) else []
            home = [c for c in parts if np.isin(h[0], c)]
            if not home or not np.isin(h, home[0]).all():
                bad.append(j)
        if bad:
            errors.append(_summary("hole groups not inside one connected component of the "
                                   "poses seeing their landmark", bad))
    return errors
