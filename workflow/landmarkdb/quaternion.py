"""Unit quaternions in the thesis's (w, x, y, z) order (SPEC §3.3), vectorised over rows.

scipy and pycolmap store quaternions as (x, y, z, w); every array in this package and in its
Parquet files is (w, x, y, z), and conversion happens only here, through scipy's Rotation.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def from_matrix(R: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) of rotation matrices (..., 3, 3), w >= 0."""
    q = Rotation.from_matrix(R).as_quat(canonical=True, scalar_first=True)
    return np.asarray(q, dtype=np.float64)


def to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4); the norm is divided out."""
    return Rotation.from_quat(q, scalar_first=True).as_matrix()


def conjugate(q: np.ndarray) -> np.ndarray:
    """q̄ = (w, -x, -y, -z)."""
    return np.asarray(q) * np.array([1.0, -1.0, -1.0, -1.0])


def multiply(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Hamilton product q p = (αβ − u·w, α w + β u + u × w), row by row."""
    q, p = np.asarray(q, dtype=np.float64), np.asarray(p, dtype=np.float64)
    a, u = q[..., :1], q[..., 1:]
    b, w = p[..., :1], p[..., 1:]
    real = a * b - np.sum(u * w, axis=-1, keepdims=True)
    return np.concatenate([real, a * w + b * u + np.cross(u, w)], axis=-1)


def right_matrix(p: np.ndarray) -> np.ndarray:
    """Rm(p) (..., 4, 4) with q p = Rm(p) q: the real matrix of multiplication by p on the right.

    Rm(p̄) = Rm(p)ᵀ, and Rm(p) is orthogonal when p is a unit quaternion.
    """
    a, b, c, d = np.moveaxis(np.asarray(p, dtype=np.float64), -1, 0)
    return np.stack([
        np.stack([a, -b, -c, -d], axis=-1),
        np.stack([b, a, d, -c], axis=-1),
        np.stack([c, -d, a, b], axis=-1),
        np.stack([d, c, -b, a], axis=-1),
    ], axis=-2)


def angle_deg(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Angle (degrees) of the rotation taking p to q, ignoring the sign ambiguity q ~ −q.

    4·atan2(‖q − p‖, ‖q + p‖) after aligning signs: accurate for tiny angles, unlike arccos.
    """
    qn = q / np.linalg.norm(q, axis=-1, keepdims=True)
    pn = p / np.linalg.norm(p, axis=-1, keepdims=True)
    sign = np.where(np.sum(qn * pn, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    pn = sign * pn
    return np.degrees(4.0 * np.arctan2(np.linalg.norm(qn - pn, axis=-1),
                                       np.linalg.norm(qn + pn, axis=-1)))
