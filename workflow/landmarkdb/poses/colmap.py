"""Cross-check with COLMAP (pycolmap) on the very same features and matches.

Our keypoints and class correspondences go into a COLMAP database: one PINHOLE camera with our
intrinsics, one image per dataset image, keypoints, and for every candidate pair its raw
matches plus the two-view geometry that COLMAP's own verification
(``estimate_calibrated_two_view_geometry``, LO-RANSAC over E, F and H) finds in them. COLMAP's
incremental mapper and its global mapper (GLOMAP) then reconstruct from that database with the
intrinsics held fixed. The database and the models stay on disk for COLMAP's GUI.

Pixel convention: OpenCV puts the centre of the top-left pixel at (0, 0), COLMAP at (0.5, 0.5),
so keypoints and the principal point are shifted by +0.5 px on the way in; normalised image
coordinates, and so every pose, are unchanged.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pycolmap

from ..alignment import align_poses
from ..camera import Camera

MAPPERS = ("incremental", "global")
_PIXEL_SHIFT = 0.5


def colmap_camera(camera: Camera) -> pycolmap.Camera:
    """Our pinhole camera in COLMAP's pixel convention, focal length marked as known."""
    cam = pycolmap.Camera(model="PINHOLE", width=camera.width, height=camera.height,
                          params=[camera.fx, camera.fy, camera.cx + _PIXEL_SHIFT,
                                  camera.cy + _PIXEL_SHIFT])
    cam.has_prior_focal_length = True
    return cam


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


def map_database(mapper: str, database: str | Path, image_dir: str | Path,
                 output_dir: str | Path, *, threads: int, seed: int
                 ) -> tuple[pycolmap.Reconstruction | None, float]:
    """Run COLMAP's incremental or global mapper; the largest model and the mapping time.

    Models are written to output_dir/<k>/ (COLMAP's layout); intrinsics are not refined.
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
    opts.num_threads = threads
    opts.random_seed = seed
    start = time.perf_counter()
    models = run(database, image_dir, output_dir, options=opts)
    seconds = time.perf_counter() - start
    if not models:
        return None, seconds
    best = max(models.values(), key=lambda r: r.num_reg_images())
    return best, seconds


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


def metric_poses(rec: pycolmap.Reconstruction | None, names: list[str], targets: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses of a model moved onto ``targets`` (n, 3) by a similarity over its registered
    images; nothing is registered when fewer than 3 images are (no similarity to fit)."""
    q, c, reg = reconstruction_poses(rec, names)
    if reg.sum() < 3:
        return np.full_like(q, np.nan), np.full_like(c, np.nan), np.zeros_like(reg)
    q, c = align_poses(q, c, reg, targets)
    return q, c, reg
