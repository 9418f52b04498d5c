"""Landmark databases for localization: 3-D points, their descriptors, optional region structure.

One type serves every method, so every localizer runs on the same matcher and solvers:

* **region database** (ours, :func:`region_database`): the landmarks of one decomposition setting
  (``landmarks/<setting>.parquet``, ``regions/<setting>.parquet``), each with its 3-D point, plus
  per region its landmark rows, poses, two model views and overlapping neighbours.
* **full database** (:func:`full_database`): every retained class with a 3-D point — what a
  COLMAP/hloc user keeps.
* **subsets** (:func:`subset`): the same-budget baselines of ``selection``.

Which descriptors a landmark keeps (``descriptors=``): ``"representative"`` is the thesis's model
feature, one real member descriptor per class (the one closest to the members' mean,
``landmarks.representative``, computed from the members passed in, so it equals the landmarks
table's choice for the same members and a hold-out experiment can leave members out): the
smallest database. ``"members"`` keeps every retained member's
descriptor, i.e. the class seen from every database viewpoint: a query off the grid then finds a
descriptor taken from a nearby viewpoint, at the price of one descriptor per observation.
Classes without a 3-D point (triangulation dropped them) are not in any database: no solver can
use them. A region still remembers how many landmarks it was given (``Regions.size``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pyarrow as pa

from ..features import descriptors as descriptor_matrix
from ..landmarks import representative
from .matching import DescriptorIndex

DESCRIPTOR_CHOICES = ("representative", "members")
POINT_COLUMNS = ("class", "X", "Y", "Z")  # of points.parquet (also members_used, reprojection_error_px)


@dataclass(frozen=True)
class ModelView:
    """One of a region's two model views: image, pose, cam_from_world and its landmarks' pixels.

    ``xy`` (k, 2) are the OpenCV pixels of the region's landmark rows (``Regions.points``) in this
    image, NaN where the image does not see one.
    """

    image: str
    pose: int
    q_cam_from_world: np.ndarray  # (4,) w, x, y, z
    centre: np.ndarray  # (3,)
    xy: np.ndarray


@dataclass(frozen=True)
class Regions:
    """Region structure of a region database (region r is entry r of every field)."""

    points: tuple[np.ndarray, ...]  # rows into the database's points of the region's landmarks
    size: np.ndarray  # (R,) landmarks the decomposition gave the region (k), with or without 3-D point
    poses: tuple[np.ndarray, ...]  # database pose ids of the region
    views: tuple[tuple[ModelView, ...], ...]  # its (up to) two model views
    neighbours: tuple[np.ndarray, ...]  # overlapping regions (sharing at least one pose), sorted

    def __len__(self) -> int:
        return len(self.points)


@dataclass(frozen=True)
class LandmarkDatabase:
    """Points (class id, xyz) and descriptors, each descriptor pointing at its point's row."""

    name: str
    point_id: np.ndarray  # (n,) int64 class ids, sorted
    xyz: np.ndarray  # (n, 3) float64
    descriptors: np.ndarray  # (m, 128) float32
    descriptor_point: np.ndarray  # (m,) int64 row into point_id / xyz
    regions: Regions | None = None
    descriptor_image: np.ndarray | None = None  # (m,) row into ``images`` (members only)
    images: tuple[str, ...] = ()  # database image of each member descriptor, sorted names

    @property
    def n_points(self) -> int:
        return len(self.point_id)

    @property
    def n_descriptors(self) -> int:
        return len(self.descriptor_point)

    @cached_property
    def index(self) -> DescriptorIndex:
        """The 2-NN search structure of all descriptors (built once, on first use)."""
        return DescriptorIndex(self.descriptors, self.descriptor_point)

    @property
    def nbytes(self) -> int:
        """Payload as stored: 8-bit SIFT, xyz float64 and an int32 point index per descriptor."""
        return self.n_points * (8 + 3 * 8) + self.n_descriptors * (128 + 4)


def _points(points: pa.Table, classes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(sorted class ids, xyz) of the points table, optionally only of ``classes``."""
    cls = np.asarray(points.column("class"), dtype=np.int64)
    xyz = np.c_[tuple(np.asarray(points.column(c), dtype=np.float64) for c in POINT_COLUMNS[1:])]
    keep = np.isfinite(xyz).all(axis=1)
    if classes is not None:
        keep &= np.isin(cls, classes)
    order = np.argsort(cls[keep], kind="stable")
    return cls[keep][order], xyz[keep][order]


def _member_descriptors(members: pa.Table, point_id: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(descriptors, point row, image name) of every member (``landmarks.observations``) of the
    points."""
    cls = np.asarray(members.column("class"), dtype=np.int64)
    row = np.searchsorted(point_id, cls)
    hit = (row < len(point_id)) & (point_id[np.minimum(row, len(point_id) - 1)] == cls) \
        if len(point_id) else np.zeros(len(cls), dtype=bool)
    idx = np.flatnonzero(hit)
    desc = descriptor_matrix(members.take(pa.array(idx)))
    image = members.column("image").to_numpy(zero_copy_only=False)[idx].astype(str)
    return desc.astype(np.float32), row[idx].astype(np.int64), image


def _representatives(members: pa.Table, point_id: np.ndarray) -> np.ndarray:
    """One representative member descriptor per point (rows in point order)."""
    desc, row, _ = _member_descriptors(members, point_id)
    order = np.argsort(row, kind="stable")
    starts = np.searchsorted(row[order], np.arange(len(point_id)))
    ends = np.searchsorted(row[order], np.arange(len(point_id)), side="right")
    if np.any(ends == starts):
        raise ValueError(f"{np.count_nonzero(ends == starts)} point(s) without a member descriptor")
    if not len(point_id):
        return np.zeros((0, desc.shape[1]), np.float32)
    return np.stack([representative(desc[order[s:e]]) for s, e in zip(starts, ends)]).astype(np.float32)


def full_database(points: pa.Table, members: pa.Table, descriptors: str = "members",
                  name: str = "full") -> LandmarkDatabase:
    """Every class with a 3-D point; ``members`` is ``landmarks.observations(classes, features)``."""
    point_id, xyz = _points(points)
    return _with_descriptors(name, point_id, xyz, members, descriptors)


def _with_descriptors(name: str, point_id: np.ndarray, xyz: np.ndarray, members: pa.Table,
                      descriptors: str, regions: Regions | None = None) -> LandmarkDatabase:
    if descriptors not in DESCRIPTOR_CHOICES:
        raise ValueError(f"descriptors must be one of {DESCRIPTOR_CHOICES}, not {descriptors!r}")
    if descriptors == "members":
        desc, row, image = _member_descriptors(members, point_id)
        images, image_row = np.unique(image, return_inverse=True)
        order = np.lexsort((image_row, row))  # grouped by point, then image: deterministic
        return LandmarkDatabase(name, point_id, xyz, desc[order], row[order], regions,
                                image_row[order].astype(np.int64), tuple(images.tolist()))
    desc = _representatives(members, point_id)
    return LandmarkDatabase(name, point_id, xyz, desc, np.arange(len(point_id), dtype=np.int64),
                            regions)


def subset(db: LandmarkDatabase, classes: np.ndarray, name: str) -> LandmarkDatabase:
    """The database restricted to the points of ``classes`` (no region structure)."""
    keep = np.isin(db.point_id, np.asarray(classes, dtype=np.int64))
    new_row = np.cumsum(keep) - 1
    d_keep = keep[db.descriptor_point]
    image = db.descriptor_image[d_keep] if db.descriptor_image is not None else None
    return LandmarkDatabase(name, db.point_id[keep], db.xyz[keep], db.descriptors[d_keep],
                            new_row[db.descriptor_point[d_keep]], None, image, db.images)


def named_database(name: str, points: pa.Table, members: pa.Table, descriptors: str,
                   landmarks: pa.Table | None = None, regions: pa.Table | None = None) -> LandmarkDatabase:
    """The database a tracking or localize job names: ``full``, or a region setting's (its
    landmarks and regions tables); a setting without regions has no landmark to match."""
    if name == "full":
        return full_database(points, members, descriptors=descriptors, name="full")
    if regions.num_rows:
        return region_database(landmarks, regions, points, members, descriptors=descriptors, name=name)
    return LandmarkDatabase(name, np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 128), np.float32),
                            np.zeros(0, np.int64), Regions((), np.zeros(0, np.int64), (), (), ()))


def _overlap_neighbours(region: np.ndarray, pose: np.ndarray, n_regions: int) -> tuple[np.ndarray, ...]:
    """Per region the other regions sharing one of its poses (sorted)."""
    order = np.lexsort((region, pose))
    p, r = pose[order], region[order]
    out: list[set[int]] = [set() for _ in range(n_regions)]
    for s, e in zip(*_runs(p)):
        members = np.unique(r[s:e])
        for a in members:
            out[int(a)].update(int(b) for b in members if b != a)
    return tuple(np.array(sorted(s), dtype=np.int64) for s in out)


def _runs(sorted_keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) of the runs of equal values of a sorted array."""
    if len(sorted_keys) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    brk = np.flatnonzero(np.diff(sorted_keys)) + 1
    return np.r_[0, brk], np.r_[brk, len(sorted_keys)]


def region_database(landmarks: pa.Table, regions: pa.Table, points: pa.Table, members: pa.Table,
                    descriptors: str = "representative", name: str = "regions") -> LandmarkDatabase:
    """The region database of one setting (tables: ``landmarks.LANDMARKS_SCHEMA``,
    ``regions.REGIONS_SCHEMA``, points.parquet, ``landmarks.observations``).

    Region ids are renumbered 0..R-1 in the order of the regions table's ids; the region list
    follows the regions table (every region, also one the landmark table has no views for).
    """
    reg = np.asarray(regions.column("region"), dtype=np.int64)
    reg_pose = np.asarray(regions.column("pose"), dtype=np.int64)
    feats_col = regions.column("features").to_pylist()
    ids, first, dense = np.unique(reg, return_index=True, return_inverse=True)
    feats = [np.asarray(feats_col[f], dtype=np.int64) for f in first]
    used = np.unique(np.concatenate(feats)) if feats else np.zeros(0, np.int64)
    point_id, xyz = _points(points, used)

    def rows_of(classes: np.ndarray) -> np.ndarray:
        r = np.searchsorted(point_id, classes)
        ok = (r < len(point_id)) & (point_id[np.minimum(r, max(len(point_id) - 1, 0))] == classes)
        return r[ok].astype(np.int64) if len(point_id) else np.zeros(0, np.int64)

    region_rows = tuple(rows_of(f) for f in feats)
    views = _model_views(landmarks, ids, point_id, region_rows)
    structure = Regions(
        points=region_rows,
        size=np.array([len(f) for f in feats], dtype=np.int64),
        poses=tuple(np.unique(reg_pose[dense == r]) for r in range(len(ids))),
        views=views,
        neighbours=_overlap_neighbours(dense.astype(np.int64), reg_pose, len(ids)),
    )
    return _with_descriptors(name, point_id, xyz, members, descriptors, structure)


def _model_views(landmarks: pa.Table, region_ids: np.ndarray, point_id: np.ndarray,
                 region_rows: tuple[np.ndarray, ...]) -> tuple[tuple[ModelView, ...], ...]:
    """Per region its model views from the landmarks table (pixels in region_rows order)."""
    if landmarks.num_rows == 0:
        return tuple(() for _ in region_ids)
    cols = {c: landmarks.column(c).to_numpy(zero_copy_only=False)
            for c in ("region", "view", "image", "pose", "feature", "x", "y", "qw_cam_from_world",
                      "qx_cam_from_world", "qy_cam_from_world", "qz_cam_from_world",
                      "center_x", "center_y", "center_z")}
    out = []
    for r, rows in zip(region_ids, region_rows):
        at = np.flatnonzero(cols["region"] == r)
        views = []
        for v in np.unique(cols["view"][at]):
            sel = at[cols["view"][at] == v]
            xy = np.full((len(rows), 2), np.nan)
            pos = {int(c): i for i, c in enumerate(point_id[rows])}
            for s in sel:
                i = pos.get(int(cols["feature"][s]))
                if i is not None and cols["x"][s] is not None:
                    xy[i] = (float(cols["x"][s]), float(cols["y"][s]))
            s0 = sel[0]
            q = np.array([cols[c][s0] for c in ("qw_cam_from_world", "qx_cam_from_world",
                                                 "qy_cam_from_world", "qz_cam_from_world")], float)
            centre = np.array([cols[c][s0] for c in ("center_x", "center_y", "center_z")], float)
            views.append(ModelView(str(cols["image"][s0]), int(cols["pose"][s0]), q, centre, xy))
        out.append(tuple(views))
    return tuple(out)


def visibility_rows(members: pa.Table, db: LandmarkDatabase) -> tuple[np.ndarray, np.ndarray]:
    """(pose, class) pairs, unique, of the members whose class is a point of ``db``: the input of
    the ``selection`` baselines."""
    cls = np.asarray(members.column("class"), dtype=np.int64)
    pose = np.asarray(members.column("pose"), dtype=np.int64)
    keep = np.isin(cls, db.point_id)
    pairs = np.unique(np.c_[pose[keep], cls[keep]], axis=0)
    return pairs[:, 0], pairs[:, 1]



@dataclass(frozen=True)
class ImagePoses:
    """Nominal pose of every database image of ``LandmarkDatabase.images`` (same order)."""

    x: np.ndarray
    y: np.ndarray
    yaw_deg: np.ndarray


def image_poses(db: LandmarkDatabase, poses: pa.Table) -> ImagePoses:
    """The poses.csv rows (``dataset.read_poses``) of the database's images."""
    lookup = {name: i for i, name in enumerate(poses.column("image").to_pylist())}
    missing = [n for n in db.images if n not in lookup]
    if missing:
        raise ValueError(f"{len(missing)} database image(s) not in the poses table, e.g. {missing[0]!r}")
    rows = np.array([lookup[n] for n in db.images], dtype=np.int64)
    col = {c: np.asarray(poses.column(c), np.float64)[rows] for c in ("x", "y", "yaw_deg")}
    return ImagePoses(col["x"], col["y"], col["yaw_deg"])
