"""3-D landmarks: every retained feature class triangulated from the fitted camera poses.

The classes stage checks a class's geometry under the *nominal* poses of poses.csv (level cameras,
~1 deg heading error; ``classes_geometry``). The pose fit knows every image's pose several times
better, so each member is again a viewing ray, now from its image's fitted camera
(``poses.parquet``, method ``ours``), and the same least-squares ray point and worst-first member
removal (:func:`classes_geometry.consistent_members`) run with a tighter ray residual bound. A
class keeps its point when at least ``min_members`` members remain and their rays span at least
``min_triangulation_deg`` (nearly parallel rays fix no depth). Members of images the fit did not
register are not used. The point's reprojection error is the RMS pixel distance between the
kept members' keypoints and the point projected into their fitted cameras.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
from scipy.spatial.transform import Rotation

from ..camera import Camera
from ..classes.geometry import consistent_members, ray_point

POINTS_SCHEMA = pa.schema([
    ("class", pa.int32()),
    ("X", pa.float64()),
    ("Y", pa.float64()),
    ("Z", pa.float64()),
    ("members_used", pa.int32()),
    ("reprojection_error_px", pa.float64()),
])


@dataclass(frozen=True)
class PointParams:
    """``localize.points`` of the config."""

    max_ray_residual_deg: float   # a member whose ray misses the point by more leaves the class
    max_size_ratio: float         # largest ratio of two kept members' metric keypoint sizes
    min_members: int              # fewest kept members of a triangulated class (>= 2)
    min_triangulation_deg: float  # smallest largest angle between two kept rays

    @classmethod
    def from_config(cls, section: dict) -> PointParams:
        return cls(float(section["max_ray_residual_deg"]), float(section["max_size_ratio"]),
                   int(section["min_members"]), float(section["min_triangulation_deg"]))


@dataclass(frozen=True)
class Points:
    """Triangulated classes, and which members each used."""

    table: pa.Table     # POINTS_SCHEMA, sorted by class
    used: np.ndarray    # (n_members,) bool: the member is one of its class's kept members


def world_rays(camera: Camera, u: np.ndarray, v: np.ndarray, q_cam_from_world: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Unit world-frame viewing rays of pixels (u, v) in cameras with the given w-first
    cam_from_world quaternions (one per pixel), and the cameras' forward axes."""
    R_wc = Rotation.from_quat(np.asarray(q_cam_from_world)[:, [1, 2, 3, 0]]).inv()
    cam = np.c_[(np.asarray(u, np.float64) - camera.cx) / camera.fx,
                (np.asarray(v, np.float64) - camera.cy) / camera.fy, np.ones(len(u))]
    rays = R_wc.apply(cam / np.linalg.norm(cam, axis=1, keepdims=True))
    return rays, R_wc.apply(np.tile([0.0, 0.0, 1.0], (len(u), 1)))


def triangulate(camera: Camera, member_class: np.ndarray, u: np.ndarray, v: np.ndarray,
                size: np.ndarray, q_cam_from_world: np.ndarray, centres: np.ndarray,
                params: PointParams) -> Points:
    """Triangulate every class of the members (module doc).

    Per member: its class id, keypoint pixel (u, v) and size (px), and its image's fitted
    cam_from_world (w-first quaternion) and camera centre; NaN poses mark unregistered images.
    """
    member_class = np.asarray(member_class, dtype=np.int64)
    registered = np.isfinite(q_cam_from_world).all(axis=1) & np.isfinite(centres).all(axis=1)
    used = np.zeros(len(member_class), dtype=bool)
    rows: dict[str, list] = {name: [] for name in POINTS_SCHEMA.names}
    idx = np.flatnonzero(registered)
    if len(idx) == 0:
        return Points(POINTS_SCHEMA.empty_table(), used)
    rays, forward = world_rays(camera, u[idx], v[idx], q_cam_from_world[idx])
    size = np.asarray(size, dtype=np.float64)[idx]
    C, uv = np.asarray(centres, np.float64)[idx], np.c_[u, v][idx]
    order = np.argsort(member_class[idx], kind="stable")
    cls_sorted = member_class[idx][order]
    bounds = np.flatnonzero(np.diff(cls_sorted, prepend=-1, append=-1))
    R_cw = Rotation.from_quat(np.asarray(q_cam_from_world)[idx][:, [1, 2, 3, 0]])
    cos_min = np.cos(np.radians(params.min_triangulation_deg))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        m = order[lo:hi]
        if len(m) < params.min_members:
            continue
        keep = consistent_members(C[m], rays[m], forward[m], size[m], camera.fx,
                                  params.max_ray_residual_deg, params.max_size_ratio)
        k = m[keep]
        if len(k) < max(2, params.min_members):
            continue
        d = rays[k]
        if (d @ d.T).min() > cos_min:  # no two kept rays as far apart as min_triangulation_deg
            continue
        point = ray_point(C[k], d)
        cam = R_cw[k].apply(point - C[k])
        if (cam[:, 2] <= 0).any():
            continue
        proj = camera.project(cam)
        err = np.sqrt(np.mean(np.sum((proj - uv[k]) ** 2, axis=1)))
        used[idx[k]] = True
        for name, val in zip(POINTS_SCHEMA.names, (int(cls_sorted[lo]), *point, len(k), float(err))):
            rows[name].append(val)
    return Points(pa.table(rows, schema=POINTS_SCHEMA), used)


def member_inputs(classes: pa.Table, features: pa.Table, fitted: pa.Table, names: list[str],
                  source: str) -> tuple[np.ndarray, np.ndarray, dict]:
    """The retained class members and :func:`triangulate`'s per-member inputs from the stage
    tables: classes.parquet and features.parquet (same rows), the fitted poses of method ours and
    the dataset's image names. Returns (member row indices into classes, class ids, kwargs)."""
    from ..poses.tables import image_index, read_method  # table edge helpers of the poses stage

    rows = np.flatnonzero(np.asarray(classes.column("class").is_valid()))
    q, centres, registered = read_method(fitted, names, source)
    q[~registered], centres[~registered] = np.nan, np.nan
    img = image_index(classes.column("image").take(pa.array(rows)), names, source)

    def floats(name: str) -> np.ndarray:
        return np.asarray(features.column(name), np.float64)[rows]

    cls = np.asarray(classes.column("class").take(pa.array(rows)), np.int64)
    return rows, cls, {"u": floats("x"), "v": floats("y"), "size": floats("size"),
                       "q_cam_from_world": q[img], "centres": centres[img]}


def _triangulated(camera: Camera, classes: pa.Table, features: pa.Table, fitted: pa.Table, names: list[str],
                  params: PointParams, source: str) -> tuple[np.ndarray, np.ndarray, Points]:
    """(member rows, member classes, points) of :func:`member_inputs` and :func:`triangulate`."""
    rows, cls, kwargs = member_inputs(classes, features, fitted, names, source)
    return rows, cls, triangulate(camera, cls, params=params, **kwargs)


def triangulate_dataset(camera: Camera, classes: pa.Table, features: pa.Table, fitted: pa.Table,
                        names: list[str], params: PointParams, source: str) -> tuple[Points, dict]:
    """Every retained class of the stage tables (as for :func:`member_inputs`) triangulated, and
    the summary the points metrics fragment reports."""
    _, cls, points = _triangulated(camera, classes, features, fitted, names, params, source)
    err = np.asarray(points.table.column("reprojection_error_px"))
    used = np.asarray(points.table.column("members_used"))
    summary = {"classes": int(len(np.unique(cls))), "points": points.table.num_rows,
               "members": int(len(cls)), "members_used": int(points.used.sum()),
               "reprojection_error_px_median": float(np.median(err)) if len(err) else None,
               "members_used_median": float(np.median(used)) if len(used) else None,
               **vars(params)}
    return points, summary


def refined_class_ids(camera: Camera, classes: pa.Table, features: pa.Table, fitted: pa.Table,
                      names: list[str], params: PointParams, source: str) -> tuple[np.ndarray, np.ndarray]:
    """Class id of every row of classes.parquet (-1: none) before and after the triangulation
    (a member its point does not use loses its class): what rule points_truth scores."""
    rows, _, points = _triangulated(camera, classes, features, fitted, names, params, source)
    before = classes.column("class").fill_null(-1).to_numpy().astype(np.int64)
    after = np.full_like(before, -1)
    after[rows[points.used]] = before[rows[points.used]]
    return before, after
