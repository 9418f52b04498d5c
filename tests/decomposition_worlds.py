"""Worlds for the decomposition tests: the thesis's figures and a hypothesis strategy."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from hypothesis import strategies as st

from landmarkdb.pose_graph import grid_adjacency
from landmarkdb.world import Decomposition, World


def figure_3_1() -> World:
    """[D0] Fig. 3.1: a square room around a square obstacle, 8 features on the perimeter.

    A 9 x 9 grid without its central 3 x 3 block (72 poses). Features 1..8 run clockwise from the
    top-left corner: odd ids sit in corners and see the two corridors meeting there, even ids sit
    in the middle of a wall and see that wall's corridor. {2, 4, 6, 8} is a 4-region cover in
    which every feature is needed; {1, 5} (or {3, 7}) is the optimum with 2 regions.
    """
    gi, gj = np.divmod(np.arange(81), 9)
    ring = ~((gi >= 3) & (gi <= 5) & (gj >= 3) & (gj <= 5))
    gi, gj = gi[ring], gj[ring]
    top, bottom, left, right = gi <= 2, gi >= 6, gj <= 2, gj >= 6
    areas = [np.zeros(len(gi), bool), top | left, top, top | right, right, bottom | right, bottom,
             bottom | left, left]
    return World(grid_adjacency(gi, gj), sp.csr_array(np.stack(areas, axis=1)),
                 positions=np.c_[gi, gj].astype(float))


def figure_3_2() -> World:
    """SPEC §1.5's instance for [D0] Fig. 3.2: path A-B-C-D, k = 2."""
    return World.from_sets([(0, 1), (1, 2), (2, 3)], [{1, 2}, {3, 4}, {4, 5, 6}, {1, 5, 6}])


SET_COVER = [{0, 1}, {2}, {0, 3}, {2, 3}]  # [D0] Fig. 4.1 over U = {A, B, C, D} = {0, 1, 2, 3}


def figure_4_1() -> World:
    """The set-cover reduction of [D0] Fig. 4.1 / SPEC §1.7: a star, hub 4 sees every feature."""
    visible = [{j for j, s in enumerate(SET_COVER) if u in s} for u in range(4)]
    return World.from_sets([(u, 4) for u in range(4)], visible + [set(range(len(SET_COVER)))])


def path_world(visible: list[set[int]], n_features: int | None = None) -> World:
    """Poses 0..n-1 on a path with the given visibility sets."""
    return World.from_sets([(i, i + 1) for i in range(len(visible) - 1)], visible, n_features)


def as_lists(dec: Decomposition) -> tuple:
    """A decomposition as nested lists, for equality assertions."""
    return ([r.tolist() for r in dec.regions], [f.tolist() for f in dec.features],
            [h.tolist() for h in dec.holes], [f.tolist() for f in dec.hole_features])


def random_world(rng: np.random.Generator, rows: int, cols: int, n_features: int,
                 connectivity: int = 4, drop: float = 0.15, noise: float = 0.05) -> World:
    """A grid with missing poses, disc visibility areas and random flips (holes, split areas)."""
    gi, gj = np.divmod(np.arange(rows * cols), cols)
    keep = rng.random(rows * cols) >= drop
    keep[rng.integers(rows * cols)] = True
    gi, gj = gi[keep], gj[keep]
    cx, cy = rng.uniform(-1, rows, n_features), rng.uniform(-1, cols, n_features)
    radius = rng.uniform(0.5, 4.0, n_features)
    vis = (gi[:, None] - cx) ** 2 + (gj[:, None] - cy) ** 2 <= radius**2
    vis ^= rng.random(vis.shape) < noise
    return World(grid_adjacency(gi, gj, connectivity), sp.csr_array(vis))


@st.composite
def worlds(draw, max_side: int = 7, max_features: int = 14) -> World:
    """Small random grid worlds (see :func:`random_world`)."""
    return random_world(
        np.random.default_rng(draw(st.integers(0, 2**32 - 1))),
        rows=draw(st.integers(1, max_side)), cols=draw(st.integers(1, max_side)),
        n_features=draw(st.integers(1, max_features)),
        connectivity=draw(st.sampled_from([4, 8])),
    )
