"""The localize stage composed: every method of one job, from its databases to its estimates.

``localize_full`` job: the full database and the nearest database pose (:func:`run_full`).
``localize_setting`` job (one region setting, :func:`run_setting`), by output name:

* ``regions``: the region database with the thesis's region localizer, kidnapped (no prior);
* ``online``: the same on-line: each protocol's queries along a nearest-neighbour path, the
  previous estimate as prior (only the neighbourhood of the region holding it searched first);
* ``flat``: the setting's landmark set localized like the full database (the selection measured
  apart from the localizer);
* ``kcover``, ``random``, ``ilp``: the same-budget baselines, as many points as the region
  database, localized like the full database (K-cover and the ILP cover the setting's nodes:
  poses, or database images for a view-level setting);
* ``kcover-online``, ``full-online``: K-cover and the full database on the same path with an
  equally informed prior: the points seen from database poses within the radius of the region
  neighbourhood the region database would search around the same previous position.

Every database is built once per job from the shared inputs (members.parquet, points.parquet);
each query's RANSAC draws from its own generator ``[seed, salt, query]``, so a method's estimates
do not depend on the order methods run in.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from ..camera import Camera
from ..dataset import unique_poses
from ..landmarks import LANDMARKS_SCHEMA
from ..logs import log, progress
from .database import (LandmarkDatabase, full_database, image_poses, region_database, subset, visibility_rows,
                       with_seen)
from .localizer import Estimate, LocalizeParams, Prior, Query, localize_full, localize_regions, nearest_pose
from .queries import QuerySet, path_order
from .selection import k_cover, random_subset, summarization_ilp
from .tables import camera_height, nearest_grid_pose


@dataclass(frozen=True)
class RunParams:
    """What shapes an estimate (config.yaml ``localize``: descriptors, seed, ilp_node_limit,
    localizer)."""

    descriptors: str
    seed: int
    ilp_node_limit: int
    localizer: LocalizeParams

    @classmethod
    def from_config(cls, cfg: dict) -> RunParams:
        return cls(cfg["descriptors"], int(cfg["seed"]), int(cfg["ilp_node_limit"]),
                   LocalizeParams(**cfg["localizer"]))


SETTING = re.compile(r"_k(\d+)_e\d+(_views)?$")  # <algorithm>_k<k>_e<eps>, view-level with _views


@dataclass(frozen=True)
class Scene:
    """The queries of a job and what every localizer needs besides a database."""

    queries: QuerySet
    query_list: list[Query]
    camera: Camera
    height: float  # the database cameras' height (localize.tables.camera_height)
    nearest: np.ndarray  # pose id of the database pose nearest each query (-1 without truth)


@dataclass(frozen=True)
class MethodRun:
    """One method's database and estimates (query order); ``region_has_nearest`` per query for
    region databases (None where it does not apply)."""

    name: str
    db: LandmarkDatabase
    estimates: list[Estimate]
    region_has_nearest: list[bool | None]


def query_scene(queries: QuerySet, query_list: list[Query], camera: Camera, fitted: pa.Table,
                db_poses: pa.Table) -> Scene:
    """The :class:`Scene` of a query set against a database: ``fitted`` is poses.parquet (the
    cameras' height), ``db_poses`` the database's poses table (each query's nearest pose)."""
    up = unique_poses(db_poses)
    nearest = nearest_grid_pose(up["pose"], np.c_[up["x"], up["y"]], queries.truth_xy)
    return Scene(queries, query_list, camera, camera_height(fitted), nearest)


def _rng(seed: int, q: int, salt: int) -> np.random.Generator:
    return np.random.default_rng([seed, salt, q])


def _run(name: str, db: LandmarkDatabase, solve: Callable, n: int) -> list[Estimate]:
    return [solve(db, q) for q in progress(range(n), n, name)]


def _method(name: str, db: LandmarkDatabase, estimates: list[Estimate], scene: Scene,
            region_db: LandmarkDatabase | None = None) -> MethodRun:
    hit = [None] * len(estimates)
    if region_db is not None:
        nearest = scene.nearest
        hit = [bool(nearest[q] in region_db.regions.poses[e.region]) if e.region >= 0 and nearest[q] >= 0
               else None for q, e in enumerate(estimates)]
    return MethodRun(name, db, estimates, hit)


def _full_solver(scene: Scene, params: RunParams) -> Callable:
    def solve(db, q):
        return localize_full(db, scene.query_list[q], scene.camera, scene.height, params.localizer,
                             _rng(params.seed, q, 1))
    return solve


def _online(scene: Scene, solve: Callable[[int, Prior | None], Estimate], radius_db: LandmarkDatabase,
            name: str) -> list[Estimate]:
    """Each protocol's queries along a nearest-neighbour path (file order without truth), each
    localized with the previous estimate as :class:`Prior` (none after a failure). The prior
    carries no heading (consecutive queries turn at random) and the radius of the neighbourhood
    ``radius_db``'s regions would search around it."""
    queries, n = scene.queries, len(scene.query_list)
    out: list[Estimate | None] = [None] * n
    xy = queries.truth_xy if queries.has_truth else np.c_[np.arange(n), np.zeros(n)]
    reg = radius_db.regions
    done = 0
    for protocol in sorted(set(queries.protocol)):
        idx = np.flatnonzero(np.array(queries.protocol) == protocol)
        prior = None
        for q in idx[path_order(xy[idx])]:
            out[q] = est = solve(int(q), prior)
            prior = None
            if est.success:
                r = reg.holding(est.x, est.y)
                if r >= 0:
                    prior = Prior(est.x, est.y, np.nan, reg.radius(r, est.x, est.y))
        done += len(idx)
        log.info("%s: %d/%d", name, done, n)
    return out


def run_full(points: pa.Table, members: pa.Table, db_poses: pa.Table, scene: Scene,
             params: RunParams) -> dict[str, MethodRun]:
    """The ``full`` and ``nearest`` methods (output names of rule localize_full)."""
    n = len(scene.query_list)
    full = full_database(points, members, descriptors=params.descriptors, name="full")
    out = {"full": _method("full", full, _run("full", full, _full_solver(scene, params), n), scene)}
    # retrieval votes for database images: it needs every member's descriptor and image
    members_db = full if params.descriptors == "members" else full_database(
        points, members, descriptors="members", name="nearest")
    images = image_poses(members_db, db_poses)
    nearest = _run("nearest", members_db,
                   lambda db, q: nearest_pose(db, images, scene.query_list[q], params.localizer), n)
    out["nearest"] = _method("nearest", members_db, nearest, scene)
    return out


def run_setting(setting: str, k: int, landmarks: pa.Table, regions: pa.Table, points: pa.Table,
                members: pa.Table, db_poses: pa.Table, scene: Scene, params: RunParams) -> dict[str, MethodRun]:
    """The methods of one region setting (module doc), by output name of rule localize_setting."""
    query_list, n_queries, loc = scene.query_list, len(scene.query_list), params.localizer
    cam, h = scene.camera, scene.height
    full = with_seen(full_database(points, members, descriptors=params.descriptors, name="full"), members, db_poses)
    region_db = region_database(landmarks, regions, points, members, db_poses, descriptors=params.descriptors,
                                name=setting)
    kidnapped = _run(setting, region_db, lambda db, q: localize_regions(
        db, query_list[q], cam, h, loc, _rng(params.seed, q, 2)), n_queries)
    out = {"regions": _method(f"regions_{setting}", region_db, kidnapped, scene, region_db)}
    online = _online(scene, lambda q, prior: localize_regions(region_db, query_list[q], cam, h, loc,
                                                              _rng(params.seed, q, 3), prior),
                     region_db, f"online_{setting}")
    out["online"] = _method(f"online_{setting}", region_db, online, scene, region_db)

    n = region_db.n_points
    for method in ("flat", *BASELINES):
        chosen = region_db.point_id if method == "flat" else same_size_classes(
            method, setting, k, members, full, n, params.seed, params.ilp_node_limit)
        db = subset(full, chosen, f"{method}_{setting}")
        out[method] = _method(db.name, db, _run(db.name, db, _full_solver(scene, params), n_queries), scene)
    for method, db in (("kcover-online", out["kcover"].db), ("full-online", full)):
        name = f"{method}_{setting}"
        est = _online(scene, lambda q, prior, db=db: localize_full(db, query_list[q], cam, h, loc,
                                                                   _rng(params.seed, q, 5), prior),
                      region_db, name)
        out[method] = _method(name, db, est, scene)
    return out


BASELINES = ("kcover", "random", "ilp")  # the same-size baselines of a region setting


def same_size_classes(method: str, setting: str, k: int, members: pa.Table, full: LandmarkDatabase, n: int,
                      seed: int, ilp_node_limit: int) -> np.ndarray:
    """The ``n`` classes a same-size baseline (one of :data:`BASELINES`) keeps for a region
    setting with landmark size ``k``: K-cover and the ILP cover the setting's nodes (poses, or
    database images for a view-level setting) from the visibility of ``full``'s points."""
    if n == 0:
        return np.zeros(0, np.int64)
    node, cls = visibility_rows(members, full, "views" if setting.endswith("_views") else "poses")
    if method == "kcover":
        return k_cover(node, cls, n, k)
    if method == "random":
        return random_subset(cls, n, np.random.default_rng([seed, 4]))
    if method == "ilp":
        return summarization_ilp(node, cls, n, k, ilp_node_limit)
    raise ValueError(f"same-size baseline must be one of {BASELINES}, not {method!r}")


def run_database(database: str, points: pa.Table, members: pa.Table, db_poses: pa.Table,
                 regions: pa.Table | None, scene: Scene, params: RunParams) -> dict[str, MethodRun]:
    """The methods of one localize job: :func:`run_full` for ``full``, else :func:`run_setting`
    of the region setting ``<algorithm>_k<k>_e<eps>[_views]`` (its regions table; no model views)."""
    if database == "full":
        return run_full(points, members, db_poses, scene, params)
    found = SETTING.search(database)
    if found is None:
        raise ValueError(f"{database!r} is not a region setting <algorithm>_k<k>_e<eps>[_views]")
    return run_setting(database, int(found[1]), LANDMARKS_SCHEMA.empty_table(), regions, points, members,
                       db_poses, scene, params)
