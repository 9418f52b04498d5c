"""Random 2-D worlds of thesis §8.1–8.2: perimeter, obstacles, features, grid poses, visibility.

Reading of the source (SPEC §5.1–5.2, [U16], [R31], [R32]):
* a feature's angular extent is the full opening of a wedge centred on the normal of its edge
  that faces free space (inwards on the perimeter, outwards on obstacles);
* its range "from N(0.65, 0.2) to N(12.5, 1)" is d_min ~ the first, d_max ~ the second;
* poses are the vertices (i + 1/2, j + 1/2) * spacing strictly inside the perimeter and outside
  every obstacle; two grid neighbours are joined unless the segment between them touches a
  boundary edge (a sharp wall corner between them); only the largest connected part is kept,
  since a pocket the robot cannot reach is not part of its pose space.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..pose_graph import grid_adjacency
from ..world import World
from . import polygons
from .settings import SettingParams
from .visibility import blocked_segments, visibility_matrix


@dataclass(frozen=True)
class WorldGeometry:
    """The drawable side of a generated world; arrays are indexed like the World's poses/features.

    perimeter: (m, 2) counter-clockwise vertices; obstacles: one (m_i, 2) array each.
    segments: (n_edges, 4) all boundary edges [x1, y1, x2, y2], perimeter first.
    feature_xy, feature_axis: (n_features, 2) position and unit wedge axis;
    feature_extent_deg: full wedge opening; feature_range_m: (n_features, 2) [d_min, d_max];
    feature_edge: index into ``segments`` of the edge carrying each feature.
    grid_ij: (n_poses, 2) integer grid indices; pose p sits at (grid_ij[p] + 0.5) * spacing_m.
    obstacles_requested: the sampled obstacle count (some may not fit); dropped_poses: free grid
    vertices outside the largest connected part of the pose graph.
    """

    perimeter: np.ndarray
    obstacles: tuple[np.ndarray, ...]
    segments: np.ndarray
    feature_xy: np.ndarray
    feature_axis: np.ndarray
    feature_extent_deg: np.ndarray
    feature_range_m: np.ndarray
    feature_edge: np.ndarray
    grid_ij: np.ndarray
    spacing_m: float
    obstacles_requested: int
    dropped_poses: int

    @property
    def diameter_m(self) -> float:
        return polygons.diameter(self.perimeter)

    @property
    def free_area_m2(self) -> float:
        return polygons.signed_area(self.perimeter) - sum(polygons.signed_area(o) for o in self.obstacles)


def _obstacles(params: SettingParams, perimeter: np.ndarray,
               rng: np.random.Generator) -> tuple[list[np.ndarray], int]:
    """Rejection-sample obstacles inside the perimeter, ``clearance_m`` from every other boundary."""
    spec = params.obstacles
    wanted = spec.count.sample_count(rng, minimum=0)
    lo, hi = perimeter.min(axis=0), perimeter.max(axis=0)
    placed: list[np.ndarray] = []
    for _ in range(wanted):
        for _ in range(spec.attempts):
            cand = polygons.counter_clockwise(polygons.sample_shape(spec.shape, rng, rng.uniform(lo, hi)))
            if (polygons.inside(perimeter, cand).all()
                    and polygons.boundary_distance(cand, perimeter) >= spec.clearance_m
                    and all(polygons.boundary_distance(cand, o) >= spec.clearance_m
                            and not polygons.inside(cand, o[:1]).any() for o in placed)):
                placed.append(cand)
                break
    return placed, wanted


def _feature_draws(params: SettingParams, segs: np.ndarray,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Features uniformly along all boundary edges: (edge, fraction along it, extent, range)."""
    spec = params.features
    length = np.linalg.norm(segs[:, 2:] - segs[:, :2], axis=1)
    ends = np.cumsum(length)
    count = int(round(spec.per_metre * ends[-1]))
    s = np.sort(rng.uniform(0.0, ends[-1], count))
    edge = np.minimum(np.searchsorted(ends, s, side="right"), len(segs) - 1)
    t = (s - (ends[edge] - length[edge])) / length[edge]
    extent = np.clip(spec.extent_deg.sample(rng, count), 0.0, 180.0)
    d_min = spec.range_min_m.sample(rng, count, minimum=0.0)
    d_max = np.maximum(spec.range_max_m.sample(rng, count), d_min)
    return edge, t, extent, np.column_stack([d_min, d_max])


def _poses(perimeter: np.ndarray, obstacles: list[np.ndarray], spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Grid indices and positions of the grid vertices in free space."""
    lo = np.floor(perimeter.min(axis=0) / spacing).astype(int)
    hi = np.ceil(perimeter.max(axis=0) / spacing).astype(int)
    gi, gj = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij")
    ij = np.column_stack([gi.ravel(), gj.ravel()])
    xy = (ij + 0.5) * spacing
    free = polygons.inside(perimeter, xy)
    for o in obstacles:
        free &= ~polygons.inside(o, xy)
    return ij[free], xy[free]


def _pose_graph(ij: np.ndarray, xy: np.ndarray, segs: np.ndarray, connectivity: int) -> sp.csr_array:
    """Grid adjacency without the moves that a boundary edge blocks."""
    adj = sp.triu(grid_adjacency(ij[:, 0], ij[:, 1], connectivity), format="coo")
    keep = ~blocked_segments(xy[adj.row], xy[adj.col], segs)
    r, c = adj.row[keep], adj.col[keep]
    n = len(ij)
    return sp.csr_array((np.ones(2 * len(r), dtype=bool), (np.r_[r, c], np.r_[c, r])), shape=(n, n))


def build_world(
    perimeter: np.ndarray,
    obstacles: list[np.ndarray],
    feature_edge: np.ndarray,
    feature_t: np.ndarray,
    extent_deg: np.ndarray,
    range_m: np.ndarray,
    spacing_m: float,
    connectivity: int = 4,
) -> tuple[World, WorldGeometry]:
    """The World and geometry of given polygons and features (deterministic; hand-made worlds too).

    Polygons are made counter-clockwise; edge e of the concatenated boundary (perimeter first, then
    each obstacle) joins vertex e and e + 1 of its polygon in that order. Feature f sits at fraction
    feature_t[f] along edge feature_edge[f], its wedge axis is that edge's free-space normal,
    extent_deg[f] its full opening and range_m[f] = [d_min, d_max].
    """
    perimeter = polygons.counter_clockwise(np.asarray(perimeter, dtype=np.float64))
    obstacles = [polygons.counter_clockwise(np.asarray(o, dtype=np.float64)) for o in obstacles]
    polys = [perimeter, *obstacles]
    segs = np.vstack([polygons.edges(p) for p in polys])
    is_obstacle = np.repeat(np.arange(len(polys)) > 0, [len(p) for p in polys])
    edge = np.asarray(feature_edge, dtype=np.int64)
    vec = segs[edge, 2:] - segs[edge, :2]
    xy = segs[edge, :2] + np.asarray(feature_t, dtype=np.float64)[:, None] * vec
    unit = vec / np.linalg.norm(vec, axis=1, keepdims=True)
    left = np.column_stack([-unit[:, 1], unit[:, 0]])  # inward for a CCW perimeter
    axis = np.where(is_obstacle[edge, None], -left, left)  # outward for CCW obstacles
    extent = np.asarray(extent_deg, dtype=np.float64)
    ranges = np.asarray(range_m, dtype=np.float64).reshape(-1, 2)

    ij, pos = _poses(perimeter, obstacles, spacing_m)
    adj = _pose_graph(ij, pos, segs, connectivity)
    n_parts, label = connected_components(adj, directed=False)
    keep = label == np.argmax(np.bincount(label)) if n_parts > 1 else np.ones(len(ij), dtype=bool)
    idx = np.flatnonzero(keep)
    adj = sp.csr_array(adj[idx][:, idx])
    ij, pos = ij[idx], pos[idx]

    vis = visibility_matrix(pos, xy, axis, extent, ranges, edge, segs)
    geometry = WorldGeometry(
        perimeter=perimeter, obstacles=tuple(obstacles), segments=segs, feature_xy=xy,
        feature_axis=axis, feature_extent_deg=extent, feature_range_m=ranges, feature_edge=edge,
        grid_ij=ij, spacing_m=spacing_m, obstacles_requested=len(obstacles),
        dropped_poses=int((~keep).sum()),
    )
    return World(adjacency=adj, visibility=vis, positions=pos), geometry


def generate_world(params: SettingParams, rng: np.random.Generator) -> tuple[World, WorldGeometry]:
    """A random world of ``params``: the World (positions filled) and its geometry for plots."""
    perimeter = polygons.counter_clockwise(polygons.sample_shape(params.perimeter, rng, np.zeros(2)))
    obstacles, wanted = _obstacles(params, perimeter, rng)
    segs = np.vstack([polygons.edges(p) for p in [perimeter, *obstacles]])
    edge, t, extent, ranges = _feature_draws(params, segs, rng)
    world, geometry = build_world(perimeter, obstacles, edge, t, extent, ranges,
                                  params.spacing_m, params.connectivity)
    return world, replace(geometry, obstacles_requested=wanted)


def world_rng(seed: int, setting: int, index: int) -> np.random.Generator:
    """The generator of world ``index`` of ``setting``: independent streams, same world in any batch."""
    return np.random.default_rng([seed, setting, index])
