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

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
import pyarrow as pa
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..dataset import unique_poses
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
    """Region structure of a region database (region r is entry r of every per-region field).

    A region is a set of *nodes*: database poses (pose-level settings) or database images, one
    pose and heading each (view-level settings, ``node_yaw`` finite). Two regions overlap when
    they share a node; a region's *neighbourhood* is it and its overlapping neighbours.
    """

    points: tuple[np.ndarray, ...]  # rows into the database's points of the region's landmarks
    size: np.ndarray  # (R,) landmarks the decomposition gave the region (k), with or without 3-D point
    nodes: tuple[np.ndarray, ...]  # rows into node_pose / node_xy / node_yaw, sorted
    node_pose: np.ndarray  # (N,) database pose id of each node
    node_xy: np.ndarray  # (N, 2) its nominal position (m)
    node_yaw: np.ndarray  # (N,) a view node's nominal heading (deg); NaN for pose nodes
    views: tuple[tuple[ModelView, ...], ...]  # its (up to) two model views
    neighbours: tuple[np.ndarray, ...]  # overlapping regions (sharing at least one node), sorted

    def __len__(self) -> int:
        return len(self.points)

    @cached_property
    def poses(self) -> tuple[np.ndarray, ...]:
        """Database pose ids of each region (sorted, unique)."""
        return tuple(np.unique(self.node_pose[n]) for n in self.nodes)

    @cached_property
    def local(self) -> tuple[np.ndarray, ...]:
        """Landmark rows of each region's neighbourhood (sorted, unique)."""
        return tuple(np.unique(np.concatenate([self.points[r]] + [self.points[n] for n in nb]))
                     for r, nb in enumerate(self.neighbours))

    @cached_property
    def _node_regions(self) -> sp.csr_array:
        """(N, R) node-in-region incidence."""
        rows = np.concatenate(self.nodes) if self.nodes else np.zeros(0, np.int64)
        cols = np.repeat(np.arange(len(self.nodes)), [len(n) for n in self.nodes])
        return sp.csr_array((np.ones(len(rows), bool), (rows, cols)), shape=(len(self.node_pose), len(self)))

    @cached_property
    def _covered_tree(self) -> tuple[np.ndarray, cKDTree | None]:
        covered = np.flatnonzero(np.diff(self._node_regions.indptr) > 0)
        return covered, (cKDTree(self.node_xy[covered]) if len(covered) else None)

    def holding(self, x: float, y: float, yaw_deg: float = np.nan) -> int:
        """The region holding position (x, y) (and heading ``yaw_deg`` for view nodes), -1 if none.

        The node is the covered node nearest (x, y) (of those at that distance, the view nearest
        in heading); of the regions holding it, the one whose nodes' centroid is nearest (x, y),
        i.e. the region the position lies most inside (ties: lower id).
        """
        covered, tree = self._covered_tree
        if tree is None or not (np.isfinite(x) and np.isfinite(y)):
            return -1
        d, _ = tree.query([x, y])
        near = covered[np.sort(tree.query_ball_point([x, y], d + 1e-9))]
        yaw = self.node_yaw[near]
        if np.isfinite(yaw_deg) and np.isfinite(yaw).all():
            near = near[[int(np.argmin(np.abs((yaw - yaw_deg + 180.0) % 360.0 - 180.0)))]]
        inc = self._node_regions
        regions = np.unique(np.concatenate([inc.indices[inc.indptr[n]:inc.indptr[n + 1]] for n in near]))
        centroid = np.array([self.node_xy[self.nodes[r]].mean(axis=0) for r in regions])
        return int(regions[np.argmin(np.hypot(*(centroid - [x, y]).T))])

    def radius(self, r: int, x: float, y: float) -> float:
        """Farthest distance (m) from (x, y) to a node of region r's neighbourhood."""
        nodes = np.concatenate([self.nodes[r]] + [self.nodes[n] for n in self.neighbours[r]])
        return float(np.hypot(*(self.node_xy[nodes] - [x, y]).T).max())


def make_regions(points: tuple[np.ndarray, ...], size: np.ndarray, nodes: tuple[np.ndarray, ...],
                 node_pose: np.ndarray, node_xy: np.ndarray, node_yaw: np.ndarray | None = None,
                 views: tuple[tuple[ModelView, ...], ...] | None = None) -> Regions:
    """:class:`Regions` with the overlap graph computed from shared nodes (``node_yaw`` None: pose
    nodes; ``views`` None: no model views)."""
    nodes = tuple(np.unique(np.asarray(n, np.int64)) for n in nodes)
    region = np.repeat(np.arange(len(nodes)), [len(n) for n in nodes]).astype(np.int64)
    flat = np.concatenate(nodes) if nodes else np.zeros(0, np.int64)
    n_nodes = len(node_pose)
    return Regions(tuple(np.asarray(p, np.int64) for p in points), np.asarray(size, np.int64), nodes,
                   np.asarray(node_pose, np.int64), np.asarray(node_xy, np.float64).reshape(n_nodes, 2),
                   np.full(n_nodes, np.nan) if node_yaw is None else np.asarray(node_yaw, np.float64),
                   views if views is not None else tuple(() for _ in nodes),
                   _overlap_neighbours(region, flat, len(nodes)))


@dataclass(frozen=True)
class Seen:
    """Which points each database pose sees, for a prior search by position (flat databases)."""

    pose_xy: np.ndarray  # (P, 2)
    incidence: sp.csr_array  # (P, n_points) bool

    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.pose_xy)

    def points_near(self, x: float, y: float, radius: float) -> np.ndarray:
        """Point rows seen from a database pose within ``radius`` of (x, y) (sorted)."""
        poses = self._tree.query_ball_point([x, y], radius)
        inc = self.incidence
        rows = [inc.indices[inc.indptr[p]:inc.indptr[p + 1]] for p in poses]
        return np.unique(np.concatenate(rows)).astype(np.int64) if rows else np.zeros(0, np.int64)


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
    seen: Seen | None = None  # points seen from each database pose (prior search of flat databases)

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
        """Payload as stored (:func:`payload_bytes` of every point and descriptor)."""
        return payload_bytes(self.n_points, self.n_descriptors)


def payload_bytes(points: int, descriptors: int) -> int:
    """Bytes of ``points`` points and ``descriptors`` descriptors as stored: a class id and xyz
    float64 per point, 8-bit SIFT and an int32 point index per descriptor."""
    return points * (8 + 3 * 8) + descriptors * (128 + 4)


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
    """The database restricted to the points of ``classes`` (no region structure; its ``seen``
    restricted alike)."""
    keep = np.isin(db.point_id, np.asarray(classes, dtype=np.int64))
    new_row = np.cumsum(keep) - 1
    d_keep = keep[db.descriptor_point]
    image = db.descriptor_image[d_keep] if db.descriptor_image is not None else None
    seen = None if db.seen is None else Seen(db.seen.pose_xy, sp.csr_array(db.seen.incidence[:, keep]))
    return LandmarkDatabase(name, db.point_id[keep], db.xyz[keep], db.descriptors[d_keep],
                            new_row[db.descriptor_point[d_keep]], None, image, db.images, seen)


def with_seen(db: LandmarkDatabase, members: pa.Table, poses: pa.Table) -> LandmarkDatabase:
    """``db`` with :class:`Seen` from the members (``landmarks.observations``: pose, class) and
    the poses table (``dataset.read_poses``: nominal positions)."""
    up = unique_poses(poses)
    cls = np.asarray(members.column("class"), dtype=np.int64)
    pose = np.searchsorted(up["pose"], np.asarray(members.column("pose"), dtype=np.int64))
    row = np.searchsorted(db.point_id, cls)
    ok = (row < db.n_points) & (db.point_id[np.minimum(row, max(db.n_points - 1, 0))] == cls) \
        if db.n_points else np.zeros(len(cls), bool)
    inc = sp.csr_array((np.ones(int(ok.sum()), bool), (pose[ok], row[ok])), shape=(len(up["pose"]), db.n_points))
    inc.sum_duplicates()
    return replace(db, seen=Seen(np.c_[up["x"], up["y"]], inc))


def empty_database(name: str) -> LandmarkDatabase:
    """A region database without landmarks (a setting that formed no region)."""
    regions = make_regions((), np.zeros(0, np.int64), (), np.zeros(0, np.int64), np.zeros((0, 2)))
    return LandmarkDatabase(name, np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 128), np.float32),
                            np.zeros(0, np.int64), regions)


def named_database(name: str, points: pa.Table, members: pa.Table, descriptors: str, poses: pa.Table,
                   landmarks: pa.Table | None = None, regions: pa.Table | None = None) -> LandmarkDatabase:
    """The database a tracking or localize job names: ``full``, or a region setting's (its
    landmarks and regions tables, ``poses`` the dataset's poses table); a setting without regions
    has no landmark to match."""
    if name == "full":
        return full_database(points, members, descriptors=descriptors, name="full")
    if regions.num_rows:
        return region_database(landmarks, regions, points, members, poses, descriptors=descriptors, name=name)
    return empty_database(name)


def _overlap_neighbours(region: np.ndarray, node: np.ndarray, n_regions: int) -> tuple[np.ndarray, ...]:
    """Per region the other regions sharing one of its nodes (sorted)."""
    order = np.lexsort((region, node))
    p, r = node[order], region[order]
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
                    poses: pa.Table, descriptors: str = "representative", name: str = "regions"
                    ) -> LandmarkDatabase:
    """The region database of one setting (tables: ``landmarks.LANDMARKS_SCHEMA``, the regions
    table of a pose-level or a view-level setting (with an ``image`` column), points.parquet,
    ``landmarks.observations``, and the dataset's poses table ``dataset.read_poses``: the nodes'
    nominal positions and headings).

    Region ids are renumbered 0..R-1 in the order of the regions table's ids; the region list
    follows the regions table (every region, also one the landmark table has no views for).
    """
    reg = np.asarray(regions.column("region"), dtype=np.int64)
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
    node_pose, node_xy, node_yaw, node = _nodes(regions, poses)
    structure = make_regions(region_rows, np.array([len(f) for f in feats], dtype=np.int64),
                             tuple(node[dense == r] for r in range(len(ids))), node_pose, node_xy, node_yaw,
                             _model_views(landmarks, ids, point_id, region_rows))
    return _with_descriptors(name, point_id, xyz, members, descriptors, structure)


def _nodes(regions: pa.Table, poses: pa.Table) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """(node pose ids, xy, yaw or None, node row of each regions-table row): the dataset's poses,
    or its images when the regions table names images (a view-level setting)."""
    reg_pose = np.asarray(regions.column("pose"), dtype=np.int64)
    if "image" not in regions.column_names:
        up = unique_poses(poses)
        node = np.searchsorted(up["pose"], reg_pose)
        if np.any(node >= len(up["pose"])) or np.any(up["pose"][np.minimum(node, len(up["pose"]) - 1)] != reg_pose):
            raise ValueError("the regions table names a pose the poses table does not have")
        return up["pose"], np.c_[up["x"], up["y"]], None, node
    image = poses.column("image").to_pylist()
    lookup = {n: i for i, n in enumerate(image)}
    missing = [n for n in regions.column("image").to_pylist() if n not in lookup]
    if missing:
        raise ValueError(f"the regions table names image {missing[0]!r}, not in the poses table")
    node = np.array([lookup[n] for n in regions.column("image").to_pylist()], dtype=np.int64)
    col = {c: np.asarray(poses.column(c), np.float64) for c in ("x", "y", "yaw_deg")}
    return (np.asarray(poses.column("pose"), np.int64), np.c_[col["x"], col["y"]], col["yaw_deg"] % 360.0,
            node)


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


def visibility_rows(members: pa.Table, db: LandmarkDatabase, nodes: str = "poses"
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(node, class) pairs, unique, of the members whose class is a point of ``db``: the input of
    the ``selection`` baselines; nodes are poses (pose ids) or ``"views"`` (database images, as
    integer ids in image-name order)."""
    cls = np.asarray(members.column("class"), dtype=np.int64)
    if nodes == "views":
        node = np.unique(members.column("image").to_numpy(zero_copy_only=False).astype(str),
                         return_inverse=True)[1].astype(np.int64)
    else:
        node = np.asarray(members.column("pose"), dtype=np.int64)
    keep = np.isin(cls, db.point_id)
    pairs = np.unique(np.c_[node[keep], cls[keep]], axis=0)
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
