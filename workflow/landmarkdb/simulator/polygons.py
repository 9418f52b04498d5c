"""Polygon sampling and the small amount of planar geometry the generator needs.

Polygons are (m, 2) float arrays of vertices in counter-clockwise order, not closed (the last
vertex joins the first). Point-in-polygon tests use matplotlib's compiled ``Path``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.path import Path

from .settings import RectangleShape, Shape, StarShape

MIN_LENGTH_M = 0.25  # floor for sampled radii and side lengths, so no polygon degenerates


def signed_area(poly: np.ndarray) -> float:
    """Shoelace area: positive for counter-clockwise vertex order."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def counter_clockwise(poly: np.ndarray) -> np.ndarray:
    """The polygon with its vertices in counter-clockwise order."""
    return poly if signed_area(poly) > 0 else poly[::-1].copy()


def sample_shape(shape: Shape, rng: np.random.Generator, centre: np.ndarray) -> np.ndarray:
    """One random polygon of ``shape`` around ``centre`` (counter-clockwise)."""
    if isinstance(shape, RectangleShape):
        w = shape.width_m.sample(rng, 1, MIN_LENGTH_M)[0]
        h = shape.height_m.sample(rng, 1, MIN_LENGTH_M)[0]
        half = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
        return centre + half
    assert isinstance(shape, StarShape)
    n = shape.sides.sample_count(rng, minimum=3)
    radius = shape.radius_m.sample(rng, n, MIN_LENGTH_M)
    step = 2 * np.pi / n
    angles = rng.uniform(0, 2 * np.pi) + step * (np.arange(n) + shape.angle_jitter
                                                  * rng.uniform(-0.5, 0.5, n))
    return centre + radius[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])


def edges(poly: np.ndarray) -> np.ndarray:
    """(m, 4) segments [x1, y1, x2, y2] of a closed polygon."""
    return np.hstack([poly, np.roll(poly, -1, axis=0)])


def inside(poly: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Boolean mask of ``points`` strictly inside ``poly`` (points on the boundary are arbitrary)."""
    return Path(poly, closed=False).contains_points(points)


def _point_segment_distance(p: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """(n, m) distances from points p (n, 2) to segments seg (m, 4)."""
    a, b = seg[None, :, :2], seg[None, :, 2:]
    ab = b - a
    t = np.einsum("nmk,nmk->nm", p[:, None, :] - a, ab) / np.maximum(np.einsum("nmk,nmk->nm", ab, ab), 1e-300)
    closest = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    return np.linalg.norm(p[:, None, :] - closest, axis=-1)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def boundary_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Smallest distance between the boundaries of polygons p and q (0 if they cross)."""
    ep, eq = edges(p), edges(q)
    a1, a2 = ep[:, None, :2], ep[:, None, 2:]
    b1, b2 = eq[None, :, :2], eq[None, :, 2:]
    crossing = ((_cross(a1, a2, b1) * _cross(a1, a2, b2) <= 0)
                & (_cross(b1, b2, a1) * _cross(b1, b2, a2) <= 0))
    if crossing.any():
        return 0.0
    return float(min(_point_segment_distance(p, eq).min(), _point_segment_distance(q, ep).min()))


def diameter(poly: np.ndarray) -> float:
    """Largest distance between two vertices."""
    return float(np.max(np.linalg.norm(poly[:, None, :] - poly[None, :, :], axis=-1)))
