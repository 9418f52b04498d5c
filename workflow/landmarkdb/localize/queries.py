"""Query sets: images that never entered the database, with their true poses.

A **query** is what the robot localizes at once: the images of one ``pose`` id in the query
set's poses.csv. A rig query holds one image per database heading offset (the robot turns in
place, as when the database was captured); a single-image query holds one image. Its truth is the
position x, y and the yaw of its first image (the *base yaw*); the other images' yaw_deg minus the
base yaw are the rig's nominal heading offsets, which the localizer may use (the robot knows its
commanded turns) — their true yaws carry the preset's heading jitter, like the database's images.

For a rendered preset, :func:`query_plan` draws the queries: positions uniform and continuous
over the database's sampling area (the grid's bounding box), off the grid, farther than a
clearance from every obstacle footprint; base yaws uniform. A user's dataset brings its own
``queries/`` folder in the dataset format; :func:`read_queries` reads either.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa

from ..render.capture import cameras_table
from ..dataset import POSES_CSV_SCHEMA, image_files
from ..errors import InputError, shown
from ..reader import Column, csv_columns, member, unique_rows

RIG, SINGLE = "rig", "single"


@dataclass(frozen=True)
class QueryPlanParams:
    """``localize.queries`` of the config for one preset."""

    poses: int          # rig queries (one image per database heading each)
    single: int         # single-image queries
    seed: int           # seeds positions, yaws, jitter, exposure and sensor noise
    clearance_m: float  # smallest distance of a query position to an obstacle footprint (m)

    @classmethod
    def from_config(cls, section: dict, preset: str) -> QueryPlanParams:
        counts = section["counts"][preset]
        return cls(int(counts["poses"]), int(counts["single"]), int(section["seed"]),
                   float(section["clearance_m"]))


def sampling_area(preset: dict) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of a preset's pose grid (m)."""
    nx, ny = (int(v) for v in preset["grid"]["shape"])
    spacing = float(preset["grid"]["spacing"])
    ox, oy = (float(v) for v in preset["grid"]["origin"])
    return ox, oy, ox + (nx - 1) * spacing, oy + (ny - 1) * spacing


def free_positions(rng: np.random.Generator, n: int, area: tuple[float, float, float, float],
                   boxes: list[list[float]], clearance_m: float) -> np.ndarray:
    """(n, 2) positions uniform over ``area`` outside every box footprint grown by the clearance
    (rejection sampling)."""
    x0, y0, x1, y1 = area
    out = np.zeros((0, 2))
    for _ in range(1000):
        if len(out) >= n:
            break
        xy = rng.uniform((x0, y0), (x1, y1), size=(2 * (n - len(out)) + 8, 2))
        ok = np.ones(len(xy), bool)
        for b in boxes:
            gap = np.hypot(np.maximum(0, np.maximum(b[0] - xy[:, 0], xy[:, 0] - b[2])),
                           np.maximum(0, np.maximum(b[1] - xy[:, 1], xy[:, 1] - b[3])))
            ok &= gap > clearance_m
        out = np.r_[out, xy[ok]]
    if len(out) < n:
        raise ValueError(f"no free position in {area} with clearance {clearance_m} m")
    return out[:n]


def nearest_cells(preset: dict, xy: np.ndarray) -> np.ndarray:
    """(n, 2) grid indices of the database pose nearest to each position."""
    nx, ny = (int(v) for v in preset["grid"]["shape"])
    spacing = float(preset["grid"]["spacing"])
    origin = np.array([float(v) for v in preset["grid"]["origin"]])
    cells = np.rint((xy - origin) / spacing).astype(np.int64)
    return np.clip(cells, 0, [nx - 1, ny - 1])


def query_plan(preset: dict, params: QueryPlanParams) -> tuple[pa.Table, pa.Table]:
    """(poses table, true cameras table) of a preset's query set (module doc).

    Rig queries are poses 0..poses-1 with images ``r<pose>_o<offset>.png`` (offset: the heading
    offset in deg); single-image queries follow as ``s<pose>.png``. Both draw from the preset's
    jitter (height, per-image tilt; yaw for all but a rig's first image) and exposure model.
    grid_i, grid_j are the nearest database grid cell (the query positions are off the grid).
    """
    rng = np.random.default_rng([params.seed, 1])
    headings = np.array([float(h) for h in preset["headings_deg"]])
    offsets = (headings - headings[0]) % 360
    jit, expo = preset["jitter"], preset["exposure"]
    z0 = float(preset["camera"]["height_m"])
    n = params.poses + params.single
    xy = free_positions(rng, n, sampling_area(preset), preset["obstacles"], params.clearance_m)
    base = rng.uniform(0.0, 360.0, n)
    cells = nearest_cells(preset, xy)
    rows: dict[str, list] = {c: [] for c in POSES_CSV_SCHEMA.names}
    views: dict[str, list] = {c: [] for c in ("image", "pose", "centre", "yaw", "pitch", "roll", "gain")}
    for q in range(n):
        rig = q < params.poses
        centre = np.array([xy[q, 0], xy[q, 1], z0 + rng.normal(0.0, jit["position_m"])])
        for k, off in enumerate(offsets if rig else offsets[:1]):
            name = f"r{q:04d}_o{int(round(off)):03d}.png" if rig else f"s{q:04d}.png"
            nominal = (base[q] + off) % 360
            yaw = nominal + (rng.normal(0.0, jit["yaw_deg"]) if rig and k > 0 else 0.0)
            pitch, roll = rng.normal(0.0, jit["tilt_deg"], 2)
            gain = float(np.clip(1.0 + rng.normal(0.0, expo["gain_sigma"]), 0.5, 1.5))
            for key, val in zip(POSES_CSV_SCHEMA.names, (name, q, int(cells[q, 0]), int(cells[q, 1]),
                                                     float(xy[q, 0]), float(xy[q, 1]), float(nominal))):
                rows[key].append(val)
            for key, val in zip(views, (name, q, centre, yaw, pitch, roll, gain)):
                views[key].append(val)
    return pa.table(rows, schema=POSES_CSV_SCHEMA), cameras_table(**views)


@dataclass(frozen=True)
class QuerySet:
    """The queries of a query folder: per image its query and heading offset, per query its
    truth (NaN without a poses.csv)."""

    images: list[str]         # image file names, grouped by query
    query: np.ndarray         # (n_images,) query index 0..n_queries-1 of each image
    offset_deg: np.ndarray    # (n_images,) nominal heading offset from the query's first image
    pose: np.ndarray          # (n_queries,) pose id of each query in poses.csv
    protocol: list[str]       # per query: "rig" (several images) or "single"
    truth_xy: np.ndarray      # (n_queries, 2) true position (m), NaN if unknown
    truth_yaw_deg: np.ndarray  # (n_queries,) true base yaw (deg), NaN if unknown

    @property
    def has_truth(self) -> bool:
        return bool(np.isfinite(self.truth_xy).all()) and len(self.pose) > 0

    def members(self, q: int) -> np.ndarray:
        """Image indices of query q."""
        return np.flatnonzero(self.query == q)


def read_queries(folder: str | os.PathLike) -> QuerySet:
    """The query set of a ``queries/`` folder: grouped by poses.csv's pose ids (file order within a
    pose; offsets from the first image's yaw_deg), or without a poses.csv every image of images/
    a single-image query without truth."""
    root = Path(folder)
    poses_csv = root / "poses.csv"
    if not poses_csv.is_file():
        names = image_files(root / "images")
        if not names:
            raise InputError(root / "images", "holds no query images")
        n = len(names)
        nan = np.full(n, np.nan)
        return QuerySet(names, np.arange(n), np.zeros(n), np.arange(n), [SINGLE] * n,
                        np.c_[nan, nan], nan)
    images, pose, x, y, yaw = _read_query_poses(poses_csv)
    ids, first, inverse = np.unique(pose, return_index=True, return_inverse=True)
    order = np.lexsort((np.arange(len(pose)), first[inverse]))  # queries in file order of first image
    rank = np.empty(len(ids), np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(ids))
    query = rank[inverse][order]
    yaw, x, y = yaw[order], x[order], y[order]
    head = np.flatnonzero(np.r_[True, query[1:] != query[:-1]])
    offset = (yaw - yaw[head][query]) % 360
    counts = np.bincount(query)
    return QuerySet([images[i] for i in order], query, offset, pose[order][head],
                    [RIG if c > 1 else SINGLE for c in counts], np.c_[x[head], y[head]], yaw[head])


_QUERY_COLUMNS = (Column("image"), Column("pose", int), Column("x", float), Column("y", float),
                  Column("yaw_deg", float))


def _read_query_poses(path: Path) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(image, pose, x, y, yaw_deg) of a query poses.csv, read by the dataset's reader
    (:mod:`landmarkdb.reader`); grid_i, grid_j are optional and unused (queries are off the grid,
    several may share a cell). Every image is a file of the query set's images/, listed once, and
    the images of one query (a rig) share one position."""
    data, lines = csv_columns(path, _QUERY_COLUMNS)
    if not lines:
        raise InputError(path, "no rows: the query set is empty")
    images = data["image"]
    for n, name in zip(lines, images):
        if not member(path.parent / "images", name, path, f"line {n}: column 'image'").is_file():
            raise InputError(path, f"line {n}: image {shown(name)} is not in {path.parent / 'images'}")
    unique_rows(path, lines, images, "image")
    first: dict[int, int] = {}
    for k, (n, pose) in enumerate(zip(lines, data["pose"])):
        j = first.setdefault(pose, k)
        if (data["x"][k], data["y"][k]) != (data["x"][j], data["y"][j]):
            raise InputError(path, f"line {n}: query pose {pose} is at ({data['x'][k]:g}, {data['y'][k]:g}) "
                                   f"but at ({data['x'][j]:g}, {data['y'][j]:g}) on line {lines[j]}: the "
                                   "images of one query are taken at one position")
    return (images, np.asarray(data["pose"], np.int64),
            *(np.asarray(data[c], np.float64) for c in ("x", "y", "yaw_deg")))


def check_not_in_database(query_images: str | os.PathLike, names: list[str],
                          database_images: str | os.PathLike) -> None:
    """InputError naming the first query image whose bytes are those of a database image: a
    query must never be a database image (it would be found at its own pose)."""
    import hashlib

    def digest(path: Path) -> bytes:
        return hashlib.blake2b(path.read_bytes(), digest_size=16).digest()

    db_dir = Path(database_images)
    database = {digest(p): p.name for p in sorted(db_dir.iterdir()) if p.is_file() and not p.name.startswith(".")}
    for name in names:
        twin = database.get(digest(Path(query_images) / name))
        if twin is not None:
            raise InputError(Path(query_images) / name, f"is the database image {db_dir / twin}: a query "
                                                        "must never be a database image")


def path_order(xy: np.ndarray) -> np.ndarray:
    """An order of the positions along a path for the on-line mode: a nearest-neighbour chain
    from the first position (each next position the nearest one not yet visited)."""
    xy = np.asarray(xy, np.float64)
    n = len(xy)
    if n == 0:
        return np.zeros(0, np.int64)
    order, left = [0], np.ones(n, bool)
    left[0] = False
    for _ in range(n - 1):
        d = np.hypot(*(xy - xy[order[-1]]).T)
        d[~left] = np.inf
        order.append(int(np.argmin(d)))
        left[order[-1]] = False
    return np.array(order, np.int64)
