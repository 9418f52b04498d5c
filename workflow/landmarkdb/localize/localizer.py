"""Localize a query (one image, or a rig of images at known yaw offsets) in a landmark database.

Every localizer shares one matcher (2-NN ratio test, ``matching``), one solver rule (6-DoF PnP
with ``solver: pnp`` where a hypothesis has at least ``pnp_min_matches`` matches, else the planar
solver) and one acceptance rule: a pose needs ``min_inliers`` inliers **among all of the query's
matches**. A query without a pose is a failure (``success`` False, NaN pose), never a fallback.

* :func:`localize_full` (flat): match against every descriptor of the database, one pose from
  all matches — what a COLMAP/hloc user does; also the same-budget baselines and a region
  setting's landmark set localized without its regions.
* :func:`localize_regions` (the thesis's region localizer, SPEC §4.1): every matched landmark
  votes for the regions holding it. Candidates are the regions with at least ``min_votes``
  votes, ordered by votes, then by support (matched landmarks of the region's neighbourhood: it
  and its overlapping regions); the first ``max_candidates`` and every region tied with the last
  of them are tried — geometry, not region ids, decides between tied regions. Each candidate is
  solved from the matches of its neighbourhood (``k (1 + |N|)`` landmarks: enough for 6-DoF PnP
  on a rig, where a region's own k are not); a neighbourhood with fewer matches than a pose
  needs inliers, or with the same matches as one already solved, is skipped. Last comes one fit on all matches (a single image's few matches are spread
  over several regions, and together they can use 6-DoF PnP where each neighbourhood alone has
  too few), so a region database never localizes worse than its landmarks do flat. Every candidate pose is scored by its inliers
  among all matches (ties: smaller summed reprojection error), and the hypotheses stop at a pose
  that explains ``stop_inlier_share`` of them (as RANSAC stops at a good enough consensus); the
  best is re-fitted on its inliers and accepted by the common rule; the region reported is the one holding the estimate
  (:meth:`Regions.holding`), not the candidate that produced it.
* A :class:`Prior` (the on-line mode: the previous estimate) narrows the search. A region
  database searches only the neighbourhood of the region holding the prior position; a flat one
  the points seen from database poses within ``Prior.radius_m`` of it (the same radius for
  every database: the runs give the region neighbourhood's). When that yields no accepted pose,
  the query is localized again without prior (the kidnapped mode), and both searches count.
* :func:`nearest_pose`: the database image with most ratio-test matches, its pose returned — the
  floor every method must beat (needs a ``descriptors="members"`` database).

``Estimate`` reports what a search costs: descriptors searched, the bytes of the points and
descriptors it touched (``database.payload_bytes``) and the wall and one-process CPU seconds of
matching and pose (``time.process_time``; the localize job runs OpenCV on one thread).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from .database import ImagePoses, LandmarkDatabase, payload_bytes
from .matching import DescriptorIndex, Matches
from .planar import planar_pose
from .pnp import PoseResult, absolute_pose, reprojection_errors

SOLVERS = ("planar", "pnp")


@dataclass(frozen=True)
class LocalizeParams:
    """Matching, voting and acceptance parameters of every localizer (config.yaml
    ``localize.localizer``: the one source of their values)."""

    ratio: float  # Lowe's ratio test
    solver: str  # "planar" | "pnp" (pnp where >= pnp_min_matches, else planar)
    max_error_px: float  # RANSAC and scoring inlier threshold, reprojection error (px)
    min_inliers: int  # a pose is accepted with at least this many inliers among all matches
    min_votes: int  # a region is a candidate with at least this many matched landmarks
    pnp_min_matches: int  # fewer matches: the planar solver
    ransac_trials: int  # planar RANSAC's maximum trials
    max_candidates: int  # region candidates solved (plus those tied with the last)
    stop_inlier_share: float  # region hypotheses stop at a pose with this share of all matches as inliers
    exact_match_max: int  # databases up to this many descriptors: exact 2-NN, else FLANN
    flann_checks: int  # FLANN leaves visited per query descriptor

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, not {self.solver!r}")
        if self.min_inliers < 3:
            raise ValueError("min_inliers must be at least 3 (two matches always fit a level pose)")


@dataclass(frozen=True)
class Query:
    """Per image: keypoints (n, 2) OpenCV pixels, descriptors (n, 128), yaw offset (deg) from the
    unknown base heading."""

    keypoints: tuple[np.ndarray, ...]
    descriptors: tuple[np.ndarray, ...]
    yaw_offsets_deg: tuple[float, ...]


@dataclass(frozen=True)
class Prior:
    """What the robot believes before a query: its previous estimate, and for a flat database
    the search radius (m) around it."""

    x: float
    y: float
    yaw_deg: float
    radius_m: float = np.nan


@dataclass(frozen=True)
class Estimate:
    """Result of one query; x, y, yaw_deg are NaN when ``success`` is False."""

    x: float
    y: float
    yaw_deg: float  # base heading (offset 0), [0, 360)
    success: bool
    region: int  # region holding the estimate (-1: none, or not a region database)
    n_matches: int  # ratio-test matches of the query (whole search, all images)
    n_inliers: int
    seconds: float  # wall time of matching and pose
    cpu_seconds: float  # process CPU time of the same
    candidates: int  # pose hypotheses solved
    descriptors_searched: int  # database descriptors the query was matched against
    bytes_touched: int  # payload bytes of the points and descriptors searched
    prior_used: bool = False  # the prior search gave the pose (no kidnapped fallback)


@dataclass(frozen=True)
class _Correspondences:
    uv: np.ndarray  # (n, 2)
    point: np.ndarray  # (n,) database point row
    image: np.ndarray  # (n,) query image index

    def __len__(self) -> int:
        return len(self.point)

    def take(self, keep: np.ndarray) -> _Correspondences:
        return _Correspondences(self.uv[keep], self.point[keep], self.image[keep])


@dataclass
class _Search:
    """Running cost of one query's searches."""

    searched: int = 0
    nbytes: int = 0
    matches: int = 0
    tried: int = 0


def _match_query(db: LandmarkDatabase, query: Query, params: LocalizeParams, cost: _Search,
                 points: np.ndarray | None = None) -> tuple[_Correspondences, list[Matches]]:
    """2D-3D correspondences of all query images against the descriptors of ``points`` (point
    rows; None: all), counted into ``cost``."""
    if points is None:
        index, rows = db.index, None
        cost.searched += db.n_descriptors
        cost.nbytes += db.nbytes
    else:
        rows = np.flatnonzero(np.isin(db.descriptor_point, points))
        index = DescriptorIndex(db.descriptors[rows], db.descriptor_point[rows])
        cost.searched += len(rows)
        cost.nbytes += payload_bytes(len(points), len(rows))
    uv, point, image, per_image = [], [], [], []
    for i, (kp, qd) in enumerate(zip(query.keypoints, query.descriptors)):
        m = index.match(qd, params.ratio, params.exact_match_max, params.flann_checks)
        if rows is not None:
            m = Matches(m.keypoint, rows[m.descriptor], m.distance)
        per_image.append(m)
        uv.append(np.asarray(kp, np.float64)[m.keypoint].reshape(-1, 2))
        point.append(db.descriptor_point[m.descriptor])
        image.append(np.full(len(m), i, np.int64))
    corr = _Correspondences(np.concatenate(uv), np.concatenate(point).astype(np.int64), np.concatenate(image))
    cost.matches += len(corr)
    return corr, per_image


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


def _score(db: LandmarkDatabase, corr: _Correspondences, pose: PoseResult, query: Query, camera: Camera,
           params: LocalizeParams) -> tuple[np.ndarray, tuple[int, float]]:
    """(inliers among ``corr``, score: inlier count, then minus their summed error)."""
    err = reprojection_errors(pose, corr.uv, db.xyz[corr.point], corr.image, query.yaw_offsets_deg, camera)
    inl = err < params.max_error_px
    return inl, (int(inl.sum()), -float(err[inl].sum()))


def _best_pose(db: LandmarkDatabase, corr: _Correspondences, hypotheses: list[np.ndarray], query: Query,
               camera: Camera, height: float, params: LocalizeParams, rng: np.random.Generator,
               cost: _Search) -> tuple[PoseResult, np.ndarray] | None:
    """The best-scoring pose of the hypotheses (masks into ``corr``: the matches each is solved
    from) re-fitted on its inliers among all of ``corr``, with those inliers; None if no pose.
    Fewer matches than ``min_inliers`` cannot give an accepted pose and are not solved; the
    hypotheses stop at a pose that explains ``stop_inlier_share`` of all matches."""
    if len(corr) < params.min_inliers:
        return None
    best = None
    for keep in hypotheses:
        pose = _solve(db, corr.take(keep), query, camera, height, params, rng)
        cost.tried += 1
        if pose is None:
            continue
        inl, score = _score(db, corr, pose, query, camera, params)
        if best is None or score > best[2]:
            best = (pose, inl, score)
        if score[0] >= max(params.min_inliers, params.stop_inlier_share * len(corr)):
            break
    if best is None:
        return None
    pose, inl, score = best
    if np.count_nonzero(inl) > np.count_nonzero(pose.inliers):  # more inliers than it was solved on
        refit = _solve(db, corr.take(inl), query, camera, height, params, rng)
        if refit is not None:
            r_inl, r_score = _score(db, corr, refit, query, camera, params)
            if r_score >= score:
                pose, inl = refit, r_inl
    return pose, inl


def _estimate(found: tuple[PoseResult, np.ndarray] | None, params: LocalizeParams, cost: _Search,
              clock: tuple[float, float], db: LandmarkDatabase, prior_used: bool = False) -> Estimate:
    wall, cpu = time.perf_counter() - clock[0], time.process_time() - clock[1]
    n_in = int(found[1].sum()) if found is not None else 0
    if found is None or n_in < params.min_inliers:
        return Estimate(np.nan, np.nan, np.nan, False, -1, cost.matches, n_in, wall, cpu, cost.tried,
                        cost.searched, cost.nbytes)
    pose = found[0]
    x, y, yaw = float(pose.centre[0]), float(pose.centre[1]), float(pose.yaw_deg)
    region = db.regions.holding(x, y, yaw) if db.regions is not None else -1
    return Estimate(x, y, yaw, True, region, cost.matches, n_in, wall, cpu, cost.tried, cost.searched,
                    cost.nbytes, prior_used)


def _accepted(found: tuple[PoseResult, np.ndarray] | None, params: LocalizeParams) -> bool:
    return found is not None and int(found[1].sum()) >= params.min_inliers


def _flat(db, query, camera, height, params, rng, cost, points=None):
    corr, _ = _match_query(db, query, params, cost, points)
    return _best_pose(db, corr, [np.ones(len(corr), bool)], query, camera, height, params, rng, cost)


def localize_full(db: LandmarkDatabase, query: Query, camera: Camera, height: float,
                  params: LocalizeParams, rng: np.random.Generator, prior: Prior | None = None) -> Estimate:
    """One pose from the query's matches to every descriptor of ``db`` (module doc); with a
    ``prior``, first to those of the points seen within its radius (``db.seen``)."""
    clock, cost = (time.perf_counter(), time.process_time()), _Search()
    if prior is not None:
        if db.seen is None or not np.isfinite(prior.radius_m):
            raise ValueError(f"database {db.name!r}: a prior search needs db.seen and a finite radius")
        found = _flat(db, query, camera, height, params, rng, cost,
                      db.seen.points_near(prior.x, prior.y, prior.radius_m))
        if _accepted(found, params):
            return _estimate(found, params, cost, clock, db, prior_used=True)
    return _estimate(_flat(db, query, camera, height, params, rng, cost), params, cost, clock, db)


def candidate_regions(db: LandmarkDatabase, matched: np.ndarray, params: LocalizeParams) -> np.ndarray:
    """Regions to solve, in order (module doc): ``matched`` marks the matched point rows."""
    reg = db.regions
    votes = np.array([np.count_nonzero(matched[p]) for p in reg.points], np.int64)
    support = np.array([np.count_nonzero(matched[p]) for p in reg.local], np.int64)
    ids = np.flatnonzero(votes >= params.min_votes)
    ids = ids[np.lexsort((ids, -support[ids], -votes[ids]))]
    if len(ids) <= params.max_candidates:
        return ids
    last = ids[params.max_candidates - 1]
    tied = (votes[ids] == votes[last]) & (support[ids] == support[last])
    return ids[(np.arange(len(ids)) < params.max_candidates) | tied]


def _regions_search(db, query, camera, height, params, rng, cost, regions_to_try=None):
    """Match against all region landmarks (or those of ``regions_to_try``' neighbourhoods), then
    solve the candidates' neighbourhoods and keep the best pose over all matches."""
    reg = db.regions
    points = None if regions_to_try is None else np.unique(np.concatenate([reg.local[r] for r in regions_to_try]))
    corr, _ = _match_query(db, query, params, cost, points)
    matched = np.zeros(db.n_points, bool)
    matched[corr.point] = True
    order = candidate_regions(db, matched, params) if regions_to_try is None else np.asarray(regions_to_try)
    hypotheses, seen = [], set()
    for r in order:
        keep = np.isin(corr.point, reg.local[r])
        key = np.flatnonzero(keep).tobytes()
        if np.count_nonzero(keep) >= params.min_inliers and key not in seen:
            seen.add(key)
            hypotheses.append(keep)
    every = np.ones(len(corr), bool)
    if np.flatnonzero(every).tobytes() not in seen:
        hypotheses.append(every)  # all matches jointly: a single image's few, spread over regions
    return _best_pose(db, corr, hypotheses, query, camera, height, params, rng, cost)


def localize_regions(db: LandmarkDatabase, query: Query, camera: Camera, height: float,
                     params: LocalizeParams, rng: np.random.Generator, prior: Prior | None = None) -> Estimate:
    """The thesis's region localizer (module doc); with a ``prior``, first only the neighbourhood
    of the region holding the prior position."""
    if db.regions is None:
        raise ValueError(f"database {db.name!r} has no region structure")
    clock, cost = (time.perf_counter(), time.process_time()), _Search()
    if prior is not None:
        r = db.regions.holding(prior.x, prior.y, prior.yaw_deg)
        if r >= 0:
            found = _regions_search(db, query, camera, height, params, rng, cost, [r])
            if _accepted(found, params):
                return _estimate(found, params, cost, clock, db, prior_used=True)
    return _estimate(_regions_search(db, query, camera, height, params, rng, cost), params, cost, clock, db)


def nearest_pose(db: LandmarkDatabase, images: ImagePoses, query: Query,
                 params: LocalizeParams) -> Estimate:
    """The pose of the database image with most ratio-test matches to one query image.

    Each match votes for the image of the database descriptor it matched (the nearest member of
    its point). The base yaw is that image's heading minus the query image's offset. A database
    without per-descriptor images (``descriptors="representative"``) is a ValueError.
    """
    if db.descriptor_image is None:
        raise ValueError(f"database {db.name!r} does not know its descriptors' images")
    clock, cost = (time.perf_counter(), time.process_time()), _Search()
    _, per_image = _match_query(db, query, params, cost)
    best = (0, -1, -1)  # (matches, database image, query image)
    for i, m in enumerate(per_image):
        if len(m) == 0:
            continue
        counts = np.bincount(db.descriptor_image[m.descriptor], minlength=len(db.images))
        j = int(np.argmax(counts))  # first maximum: deterministic
        if counts[j] > best[0]:
            best = (int(counts[j]), j, i)
    wall, cpu = time.perf_counter() - clock[0], time.process_time() - clock[1]
    if best[1] < 0:
        return Estimate(np.nan, np.nan, np.nan, False, -1, cost.matches, 0, wall, cpu, 0, cost.searched,
                        cost.nbytes)
    n, j, i = best
    yaw = (float(images.yaw_deg[j]) - float(query.yaw_offsets_deg[i])) % 360.0
    return Estimate(float(images.x[j]), float(images.y[j]), yaw, True, -1, cost.matches, n, wall, cpu, 1,
                    cost.searched, cost.nbytes)
