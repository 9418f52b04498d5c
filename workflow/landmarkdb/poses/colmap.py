"""Cross-check with COLMAP (pycolmap) on the very same features and matches.

Our keypoints and class correspondences go into a COLMAP database: one PINHOLE camera with our
intrinsics, one image per dataset image, keypoints, and for every candidate pair its raw
matches plus the two-view geometry that COLMAP's own verification
(``estimate_calibrated_two_view_geometry``, LO-RANSAC over E, F and H) finds in them. COLMAP's
incremental mapper and its global mapper (GLOMAP) then reconstruct from that database with the
intrinsics held fixed. The database and the models stay on disk for COLMAP's GUI.

Images that no chain of candidate pairs links can share no model, so the check runs once per
connected component of the image graph (:func:`image_components`; on the room preset one per
heading): each component gets its own database and mapper runs, and every model a mapper builds
is kept and scored after its own alignment (:func:`metric_poses`), not only the largest.

Pixel convention: OpenCV puts the centre of the top-left pixel at (0, 0), COLMAP at (0.5, 0.5),
so keypoints and the principal point are shifted by +0.5 px on the way in; normalised image
coordinates, and so every pose, are unchanged.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import networkx as nx
import numpy as np
import pyarrow as pa
import pycolmap

from ..alignment import align_poses
from ..camera import Camera
from ..errors import InputError
from .tables import read_method, read_models

MAPPERS = ("incremental", "global")
_PIXEL_SHIFT = 0.5


def colmap_camera(camera: Camera) -> pycolmap.Camera:
    """Our pinhole camera in COLMAP's pixel convention, focal length marked as known."""
    cam = pycolmap.Camera(model="PINHOLE", width=camera.width, height=camera.height,
                          params=[camera.fx, camera.fy, camera.cx + _PIXEL_SHIFT,
                                  camera.cy + _PIXEL_SHIFT])
    cam.has_prior_focal_length = True
    return cam


def image_components(n_images: int, a: np.ndarray, b: np.ndarray, matches: list[np.ndarray], *,
                     min_num_inliers: int) -> list[list[int]]:
    """Connected components of the image graph whose edges are the candidate pairs (a[k], b[k])
    with at least ``min_num_inliers`` matches (fewer can never pass COLMAP's verification).

    Components of at least two images, each sorted, ordered by their first image index: a
    deterministic numbering for the per-component jobs. Images without such a pair are in none.
    """
    graph = nx.Graph()
    graph.add_nodes_from(range(n_images))
    graph.add_edges_from((x, y) for x, y, m in zip(a.tolist(), b.tolist(), matches)
                         if len(m) >= min_num_inliers)
    return sorted(sorted(c) for c in nx.connected_components(graph) if len(c) >= 2)


def component_pairs(members: list[int], a: np.ndarray, b: np.ndarray, matches: list[np.ndarray]
                    ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """The pairs inside one component, their images renumbered 0..len(members) − 1."""
    local = np.full(max(int(a.max(initial=-1)), int(b.max(initial=-1)), max(members)) + 1, -1)
    local[members] = np.arange(len(members))
    keep = np.flatnonzero((local[a] >= 0) & (local[b] >= 0))
    return local[a[keep]], local[b[keep]], [matches[k] for k in keep.tolist()]


def write_database(path: str | Path, camera: Camera, names: list[str], xy: list[np.ndarray],
                   a: np.ndarray, b: np.ndarray, matches: list[np.ndarray], *,
                   min_num_inliers: int, max_error_px: float, seed: int) -> dict:
    """Write a fresh database; return the count of verified pairs and the verification time.

    xy[i] (N_i, 2) keypoints of image i in OpenCV pixels; matches[k] (m, 2) keypoint indices of
    pair (a[k], b[k]).
    """
    path = Path(path)
    path.unlink(missing_ok=True)
    cam = colmap_camera(camera)
    options = pycolmap.TwoViewGeometryOptions()
    options.min_num_inliers = min_num_inliers
    options.ransac.max_error = max_error_px
    options.ransac.random_seed = seed
    db = pycolmap.Database.open(path)
    verified, seconds = 0, 0.0
    try:
        with pycolmap.DatabaseTransaction(db):
            cam.camera_id = db.write_camera(cam)
            ids = [db.write_image(pycolmap.Image(name=n, camera_id=cam.camera_id)) for n in names]
            shifted = [np.asarray(p, dtype=np.float64) + _PIXEL_SHIFT for p in xy]
            for image_id, p in zip(ids, shifted):
                db.write_keypoints(image_id, p.astype(np.float32))
            for x, y, m in zip(a.tolist(), b.tolist(), matches):
                m = np.ascontiguousarray(m, dtype=np.uint32)
                db.write_matches(ids[x], ids[y], m)
                start = time.perf_counter()
                tvg = pycolmap.estimate_calibrated_two_view_geometry(
                    cam, shifted[x], cam, shifted[y], m, options)
                seconds += time.perf_counter() - start
                db.write_two_view_geometry(ids[x], ids[y], tvg)
                verified += len(tvg.inlier_matches) > 0
    finally:
        db.close()
    return {"verified_pairs": int(verified), "verify_seconds": seconds}


def write_component_databases(folder: str | Path, camera: Camera, names: list[str], xy: list[np.ndarray],
                              a: np.ndarray, b: np.ndarray, matches: list[np.ndarray], *,
                              min_num_inliers: int, max_error_px: float, seed: int
                              ) -> tuple[list[list[int]], dict]:
    """One database ``folder/<k>.db`` per image-graph component k (:func:`image_components`) with
    its images' keypoints and pairs (:func:`write_database`). Returns the components and the
    summary: verified pairs and verification time in all, images in no component, per component
    its database's counts and images."""
    components = image_components(len(names), a, b, matches, min_num_inliers=min_num_inliers)
    Path(folder).mkdir(parents=True, exist_ok=True)
    per_component = []
    for k, members in enumerate(components):
        ka, kb, km = component_pairs(members, a, b, matches)
        per_component.append(write_database(
            Path(folder) / f"{k}.db", camera, [names[i] for i in members],
            [xy[i] for i in members], ka, kb, km, min_num_inliers=min_num_inliers,
            max_error_px=max_error_px, seed=seed) | {"images": len(members)})
    summary = {"verified_pairs": sum(c["verified_pairs"] for c in per_component),
               "verify_seconds": sum(c["verify_seconds"] for c in per_component),
               "images_in_no_component": len(names) - sum(map(len, components)),
               "components": per_component}
    return components, summary


def map_database(mapper: str, database: str | Path, image_dir: str | Path,
                 output_dir: str | Path, *, threads: int, seed: int,
                 options: dict[str, bool | int | float] | None = None
                 ) -> tuple[list[pycolmap.Reconstruction], float]:
    """Run COLMAP's incremental or global mapper; every model it built (model k is the one in
    output_dir/<k>/, COLMAP's layout) and the mapping time. Intrinsics are not refined.

    ``options`` sets pipeline options by their pycolmap name, dotted for nested ones
    (``mapper.ba_global_ignore_redundant_points3D``, config ``poses.colmap.<mapper>``); an
    InputError names a non-numeric or unknown one.
    """
    output_dir = Path(output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    pycolmap.set_random_seed(seed)
    if mapper == "incremental":
        opts = pycolmap.IncrementalPipelineOptions()
        opts.ba_refine_focal_length = False
        opts.ba_refine_principal_point = False
        opts.ba_refine_extra_params = False
        opts.extract_colors = False
        run = pycolmap.incremental_mapping
    elif mapper == "global":
        opts = pycolmap.GlobalPipelineOptions()
        opts.mapper.bundle_adjustment.refine_focal_length = False
        opts.mapper.bundle_adjustment.refine_principal_point = False
        opts.mapper.bundle_adjustment.refine_extra_params = False
        run = pycolmap.global_mapping
    else:
        raise ValueError(f"mapper must be one of {MAPPERS}, got {mapper!r}")
    for name, value in (options or {}).items():
        if not _set_option(opts, name, value):
            raise InputError("config.yaml", f"poses.colmap.{mapper}: {type(opts).__name__} has no "
                                            f"numeric or boolean option {name!r}")
    opts.num_threads = threads
    opts.random_seed = seed
    start = time.perf_counter()
    models = run(database, image_dir, output_dir, options=opts)
    seconds = time.perf_counter() - start
    return [models[k] for k in sorted(models)], seconds


def _set_option(opts, name: str, value: float) -> bool:
    """Set the (dotted) pycolmap option ``name``, keeping its type; False if there is none."""
    *path, last = name.split(".")
    target = opts
    for part in path:
        target = getattr(target, part, None)
    current = getattr(target, last, None)
    if target is None or current is None or not isinstance(current, (bool, int, float)):
        return False
    setattr(target, last, type(current)(value))
    return True


def reconstruction_poses(rec: pycolmap.Reconstruction | None, names: list[str]
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per name: cam_from_world quaternion (w-first), camera centre, registered flag."""
    n = len(names)
    q = np.full((n, 4), np.nan)
    c = np.full((n, 3), np.nan)
    reg = np.zeros(n, dtype=bool)
    if rec is None:
        return q, c, reg
    index = {name: k for k, name in enumerate(names)}
    for image in rec.images.values():
        k = index.get(image.name)
        if k is None or not image.has_pose:
            continue
        pose = image.cam_from_world()
        x, y, z, w = pose.rotation.quat
        q[k] = (w, x, y, z)
        c[k] = image.projection_center()
        reg[k] = True
    return q, c, reg


def metric_poses(models: list[pycolmap.Reconstruction], names: list[str], targets: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Poses of every model, each moved onto ``targets`` (n, 3) by its own similarity over its
    registered images, and per image the index of its model (−1: in none). A model of fewer
    than 3 images registers nothing (no similarity to fit); an image already placed by an
    earlier model keeps that one."""
    n = len(names)
    q, c = np.full((n, 4), np.nan), np.full((n, 3), np.nan)
    model = np.full(n, -1, dtype=np.int64)
    for k, rec in enumerate(models):
        qk, ck, reg = reconstruction_poses(rec, names)
        reg &= model < 0
        if reg.sum() < 3:
            continue
        qk, ck = align_poses(qk, ck, reg, targets)
        q[reg], c[reg], model[reg] = qk[reg], ck[reg], k
    return q, c, model >= 0, model


def map_component(mapper: str, database: str | Path, image_dir: str | Path, model_dir: str | Path,
                  names: list[str], poses: pa.Table, *, threads: int, seed: int,
                  options: dict[str, bool | int | float] | None = None
                  ) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], dict]:
    """COLMAP's ``mapper`` on the database of one image-graph component (its images ``names``),
    run on a copy in ``model_dir`` (the mapper writes to its database; the models go to
    ``model_dir/sparse/<k>/``). Returns :func:`metric_poses` of every model it built, aligned
    onto the nominal positions of ``poses`` (poses table), and the job's summary."""
    model_dir = Path(model_dir)
    model_dir.mkdir(parents=True, exist_ok=True)
    copy = model_dir / "database.db"
    shutil.copyfile(database, copy)
    row = {name: r for r, name in enumerate(poses.column("image").to_pylist())}
    rows = [row[name] for name in names]
    targets = np.c_[np.asarray(poses.column("x"))[rows], np.asarray(poses.column("y"))[rows], np.zeros(len(names))]
    models, seconds = map_database(mapper, copy, image_dir, model_dir / "sparse", threads=threads, seed=seed,
                                   options=options)
    placed = metric_poses(models, names, targets)
    summary = {"map_seconds": seconds, "registered": int(placed[2].sum()),
               "points3D": sum(rec.num_points3D() for rec in models),
               "models": [{"sparse": k, "images": rec.num_reg_images(), "points3D": rec.num_points3D()}
                          for k, rec in enumerate(models)]}
    return placed, summary


def merge_components(names: list[str], components: list[tuple[pa.Table, dict, str]]
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
    """One mapper's per-component poses (``colmap_<mapper>/<k>.parquet``, its summary and its path
    for error messages, in component order) as one estimate of the images ``names``: quaternions,
    centres, registered, the model of each image numbered across components (-1: none), and the
    merged summary."""
    n = len(names)
    q, c = np.full((n, 4), np.nan), np.full((n, 3), np.nan)
    model = np.full(n, -1, dtype=np.int64)
    models, seconds = [], []
    for k, (table, summary, source) in enumerate(components):
        qk, ck, reg = read_method(table, names, source)  # NaN / False outside the component
        local = read_models(table, names, source)
        q[reg], c[reg], model[reg] = qk[reg], ck[reg], local[reg] + len(models)
        models += [{"component": k} | m for m in summary["models"]]
        seconds.append(summary["map_seconds"])
    reg = model >= 0
    summary = {"map_seconds": float(sum(seconds)), "map_seconds_max": max(seconds, default=0.0),
               "registered": int(reg.sum()), "points3D": sum(m["points3D"] for m in models),
               "components": len(seconds), "models": models}
    return q, c, reg, model, summary
