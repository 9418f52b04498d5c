"""Localize a query (one image, or a rig of images at known yaw offsets) in a landmark database.

* :func:`localize_full`: 2D-3D matching against every descriptor of the database, then one pose
  from all matches (what a COLMAP/hloc user does); also used for the same-budget baselines.
* :func:`localize_regions` (ours, thesis §7.1): match against the region landmarks, let regions
  vote, try candidates in vote order, pose from the candidate's matched landmarks only. A region
  whose every landmark (with a 3-D point) is matched is a full candidate (the thesis's rule);
  regions short of that follow, ranked by the share of their landmarks matched, then by count
  (partial visibility is the normal case for a single image, which sees about a quarter of a
  pose's panorama). Candidates need ``region_min_inliers`` matched landmarks; the first whose
  pose has that many inliers wins (two matches always fit the planar pose, so at least three).
  With ``prior_region`` (the on-line mode, thesis §7.1–7.2) the query is matched only against
  the prior region and its overlapping neighbours first; global voting follows only when none of
  them yields a pose. ``Estimate.descriptors_searched`` and ``seconds`` measure what that saves.
* :func:`nearest_pose`: the database image with most ratio-test matches, its pose returned — the
  floor every method must beat (needs a ``descriptors="members"`` database, which knows each
  descriptor's image).

``refine_with_all_matches`` (our addition; off: the thesis's pose from one region's k landmarks)
re-fits the accepted region pose on every match of the query it explains (other regions'
landmarks too), with the planar refinement.

Solvers (``LocalizeParams.solver``): ``"planar"`` (``planar``: level camera at known height,
2-point minimal sample) or ``"pnp"`` (``pnp``: pycolmap 6-DoF, generalized over the rig) where a
candidate has at least ``pnp_min_matches`` matches, planar below that. A query without a pose is
a failure (``success`` False, NaN pose), never a fallback pose.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from .database import ImagePoses, LandmarkDatabase
from .matching import DescriptorIndex, Matches
from .planar import planar_pose, reprojection
from .planar import refine as refine_planar
from .pnp import PoseResult, absolute_pose

SOLVERS = ("planar", "pnp")


@dataclass(frozen=True)
class LocalizeParams:
    """Matching, voting and acceptance parameters of every localizer."""

    ratio: float = 0.8  # Lowe's ratio test
    solver: str = "planar"  # "planar" | "pnp" (pnp where >= pnp_min_matches, else planar)
    max_error_px: float = 6.0  # RANSAC inlier threshold, reprojection error (px)
    min_inliers: int = 8  # pose accepted with at least this many inliers (full database)
    region_min_inliers: int = 4  # a region candidate needs this many matched landmarks and inliers
    pnp_min_matches: int = 12  # fewer matches: the planar solver
    ransac_trials: int = 1000  # planar RANSAC's maximum trials
    max_candidates: int = 10  # region candidates tried before giving up
    exact_match_max: int = 5000  # databases up to this many descriptors: exact 2-NN, else FLANN
    flann_checks: int = 64  # FLANN leaves visited per query descriptor
    refine_with_all_matches: bool = False  # region pose re-fitted on every match it explains

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, not {self.solver!r}")
        if self.region_min_inliers < 3:
            raise ValueError("region_min_inliers must be at least 3 (two matches always fit a pose)")


@dataclass(frozen=True)
class Query:
    """Per image: keypoints (n, 2) OpenCV pixels, descriptors (n, 128), yaw offset (deg) from the
    unknown base heading."""

    keypoints: tuple[np.ndarray, ...]
    descriptors: tuple[np.ndarray, ...]
    yaw_offsets_deg: tuple[float, ...]


@dataclass(frozen=True)
class Estimate:
    """Result of one query; x, y, yaw_deg are NaN when ``success`` is False."""

    x: float
    y: float
    yaw_deg: float  # base heading (offset 0), [0, 360)
    success: bool
    region: int  # region chosen (-1: none, or not a region database)
    n_matches: int  # ratio-test matches of the query (whole search, all images)
    n_inliers: int
    seconds: float
    candidates: int  # region candidates tried (full database: 1 when a pose was attempted)
    descriptors_searched: int  # database descriptors the query was matched against


@dataclass(frozen=True)
class _Correspondences:
    uv: np.ndarray  # (n, 2)
    point: np.ndarray  # (n,) database point row
    image: np.ndarray  # (n,) query image index

    def __len__(self) -> int:
        return len(self.point)

    def take(self, keep: np.ndarray) -> _Correspondences:
        return _Correspondences(self.uv[keep], self.point[keep], self.image[keep])


def _match_query(db: LandmarkDatabase, query: Query, params: LocalizeParams,
                 rows: np.ndarray | None = None) -> tuple[_Correspondences, list[Matches]]:
    """2D-3D correspondences of all query images against db descriptors ``rows`` (None: all)."""
    if rows is None:
        index = db.index
    else:
        index = DescriptorIndex(db.descriptors[rows], db.descriptor_point[rows])
    uv, point, image, per_image = [], [], [], []
    for i, (kp, qd) in enumerate(zip(query.keypoints, query.descriptors)):
        m = index.match(qd, params.ratio, params.exact_match_max, params.flann_checks)
        if rows is not None:
            m = Matches(m.keypoint, rows[m.descriptor], m.distance)
        per_image.append(m)
        uv.append(np.asarray(kp, np.float64)[m.keypoint].reshape(-1, 2))
        point.append(db.descriptor_point[m.descriptor])
        image.append(np.full(len(m), i, np.int64))
    return _Correspondences(np.concatenate(uv), np.concatenate(point).astype(np.int64),
                            np.concatenate(image)), per_image


def _solve(db: LandmarkDatabase, corr: _Correspondences, query: Query, camera: Camera,
           height: float, params: LocalizeParams, rng: np.random.Generator) -> PoseResult | None:
    if len(corr) < 2:
        return None
    offsets = np.asarray(query.yaw_offsets_deg, np.float64)
    xyz = db.xyz[corr.point]
    if params.solver == "pnp" and len(corr) >= params.pnp_min_matches:
        return absolute_pose(corr.uv, xyz, corr.image, offsets, camera, params.max_error_px,
                             int(rng.integers(2 ** 31 - 1)))
    return planar_pose(corr.uv, xyz, corr.image, offsets, camera, height, params.max_error_px,
                       params.ransac_trials, rng)


def _estimate(pose: PoseResult | None, ok: bool, region: int, n_matches: int, start: float,
              candidates: int, searched: int) -> Estimate:
    n_in = int(pose.inliers.sum()) if pose is not None else 0
    if ok and pose is not None:
        return Estimate(float(pose.centre[0]), float(pose.centre[1]), float(pose.yaw_deg), True, region,
                        n_matches, n_in, time.perf_counter() - start, candidates, searched)
    return Estimate(np.nan, np.nan, np.nan, False, -1, n_matches, n_in, time.perf_counter() - start,
                    candidates, searched)


def localize_full(db: LandmarkDatabase, query: Query, camera: Camera, height: float,
                  params: LocalizeParams, rng: np.random.Generator) -> Estimate:
    """One pose from the query's matches to every descriptor of ``db``."""
    start = time.perf_counter()
    corr, _ = _match_query(db, query, params)
    pose = _solve(db, corr, query, camera, height, params, rng)
    ok = pose is not None and int(pose.inliers.sum()) >= params.min_inliers
    return _estimate(pose, ok, -1, len(corr), start, int(len(corr) >= 2), db.n_descriptors)


def _candidates(db: LandmarkDatabase, matched: np.ndarray, min_votes: int,
                region_ids: np.ndarray) -> np.ndarray:
    """Regions of ``region_ids`` in vote order (module doc), at least ``min_votes`` landmarks matched."""
    reg = db.regions
    votes = np.array([np.count_nonzero(matched[reg.points[r]]) for r in region_ids], np.int64)
    size = np.array([len(reg.points[r]) for r in region_ids], np.int64)
    share = np.divide(votes, size, out=np.zeros(len(votes)), where=size > 0)
    keep = votes >= min_votes
    order = np.lexsort((region_ids[keep], -votes[keep], -share[keep]))
    return region_ids[keep][order]


def _try_regions(db: LandmarkDatabase, corr: _Correspondences, regions: np.ndarray, query: Query,
                 camera: Camera, height: float, params: LocalizeParams, rng: np.random.Generator
                 ) -> tuple[PoseResult | None, int, int]:
    """(pose, region, candidates tried) of the first accepted candidate, else (None, -1, tried)."""
    matched = np.zeros(db.n_points, bool)
    matched[corr.point] = True
    tried = 0
    for r in _candidates(db, matched, params.region_min_inliers, regions)[: params.max_candidates]:
        tried += 1
        sub = corr.take(np.isin(corr.point, db.regions.points[r]))
        pose = _solve(db, sub, query, camera, height, params, rng)
        if pose is None:
            continue
        if int(pose.inliers.sum()) >= params.region_min_inliers:
            return pose, int(r), tried
    return None, -1, tried


def _refine_all(db: LandmarkDatabase, corr: _Correspondences, pose: PoseResult, query: Query,
                camera: Camera, height: float, params: LocalizeParams) -> PoseResult:
    """The region's pose re-fitted (level camera at ``height``) on every match within the inlier
    threshold of it, when that is more than the region's own inliers."""
    offsets = np.radians(np.asarray(query.yaw_offsets_deg, np.float64))[corr.image]
    xyz = db.xyz[corr.point]
    start = np.array([pose.centre[0], pose.centre[1], np.radians(pose.yaw_deg)])
    inl = np.hypot(*reprojection(start, corr.uv, xyz, offsets, camera, height).T) < params.max_error_px
    if np.count_nonzero(inl) <= np.count_nonzero(pose.inliers):
        return pose
    p = refine_planar(start, corr.uv[inl], xyz[inl], offsets[inl], camera, height, params.max_error_px)
    err = np.hypot(*reprojection(p, corr.uv, xyz, offsets, camera, height).T)
    return PoseResult(np.array([p[0], p[1], height]), float(np.degrees(p[2]) % 360.0),
                      err < params.max_error_px)


def localize_regions(db: LandmarkDatabase, query: Query, camera: Camera, height: float,
                     params: LocalizeParams, rng: np.random.Generator,
                     prior_region: int | None = None) -> Estimate:
    """Region voting and a pose from one region's landmarks (module doc)."""
    if db.regions is None:
        raise ValueError(f"database {db.name!r} has no region structure")
    start = time.perf_counter()
    searched = tried = 0
    n_matches = 0
    if prior_region is not None and prior_region >= 0:
        local = np.r_[prior_region, db.regions.neighbours[prior_region]].astype(np.int64)
        points = np.unique(np.concatenate([db.regions.points[r] for r in local]))
        rows = np.flatnonzero(np.isin(db.descriptor_point, points))
        corr, _ = _match_query(db, query, params, rows)
        searched, n_matches = len(rows), len(corr)
        # the prior region first, then its neighbours in vote order
        pose, region, tried = _try_regions(db, corr, np.array([prior_region]), query, camera, height,
                                           params, rng)
        if pose is None:
            pose, region, more = _try_regions(db, corr, local[1:], query, camera, height, params, rng)
            tried += more
        if pose is not None:
            if params.refine_with_all_matches:
                pose = _refine_all(db, corr, pose, query, camera, height, params)
            return _estimate(pose, True, region, n_matches, start, tried, searched)
    corr, _ = _match_query(db, query, params)
    searched += db.n_descriptors
    n_matches += len(corr)
    pose, region, more = _try_regions(db, corr, np.arange(len(db.regions), dtype=np.int64), query,
                                      camera, height, params, rng)
    if pose is not None and params.refine_with_all_matches:
        pose = _refine_all(db, corr, pose, query, camera, height, params)
    return _estimate(pose, pose is not None, region, n_matches, start, tried + more, searched)


def nearest_pose(db: LandmarkDatabase, images: ImagePoses, query: Query,
                 params: LocalizeParams) -> Estimate:
    """The pose of the database image with most ratio-test matches to one query image.

    Each match votes for the image of the database descriptor it matched (the nearest member of
    its point).
    The base yaw is that image's heading minus the query image's offset. A database without
    per-descriptor images (``descriptors="representative"``) is a ValueError.
    """
    if db.descriptor_image is None:
        raise ValueError(f"database {db.name!r} does not know its descriptors' images")
    start = time.perf_counter()
    _, per_image = _match_query(db, query, params)
    best = (0, -1, -1)  # (matches, database image, query image)
    for i, m in enumerate(per_image):
        if len(m) == 0:
            continue
        counts = np.bincount(db.descriptor_image[m.descriptor], minlength=len(db.images))
        j = int(np.argmax(counts))  # first maximum: deterministic
        if counts[j] > best[0]:
            best = (int(counts[j]), j, i)
    n_matches = sum(len(m) for m in per_image)
    if best[1] < 0:
        return _estimate(None, False, -1, n_matches, start, 0, db.n_descriptors)
    n, j, i = best
    yaw = (float(images.yaw_deg[j]) - float(query.yaw_offsets_deg[i])) % 360.0
    return Estimate(float(images.x[j]), float(images.y[j]), yaw, True, -1, n_matches, n,
                    time.perf_counter() - start, 1, db.n_descriptors)
