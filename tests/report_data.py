"""A small synthetic dataset's stage outputs for the report tests, built with the real library.

Visibility areas are random rectangles on a pose grid; filtering and decomposition run the
pipeline's own functions, so the tables agree with each other as in a real run. The metrics that
come from images (classes, poses, landmarks) are hand-made numbers the tests look for in the page.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from landmarkdb import quaternion as quat
from landmarkdb.decomposition import decompose
from landmarkdb.filtering import FilterParams, filter_visibility
from landmarkdb.pose_graph import grid_adjacency
from landmarkdb.regions import regions_summary, regions_table, visibility_world
from landmarkdb.report import ReportData

CLASSES_METRICS = {
    "classes_retained": 4321, "classes_retained_min2_poses": 3210, "classes_retained_min16_poses": 876,
    "classes_excluded": {"asymmetric_match": 123, "two_features_one_pose": 45},
    "image_features": 98765,
    "image_features_excluded": {"asymmetric_match": 1234, "two_features_one_pose": 99},
    "mean_classes_per_pose": 187.5, "poses_per_class_histogram": {"1": 400, "2": 300, "3-4": 200, ">=129": 7},
}
TRUTH_METRICS = {"purity": 0.9123, "pairwise_precision": 0.987, "pairwise_recall": 0.4567,
                 "impure_classes": 17, "wrong_image_features": 23}


def _headings_quaternion(yaw_deg: np.ndarray) -> np.ndarray:
    """cam_from_world of level cameras looking along ``yaw_deg`` (OpenCV axes, z forward)."""
    a = np.radians(yaw_deg)
    z = np.c_[np.cos(a), np.sin(a), np.zeros_like(a)]
    x = np.c_[np.sin(a), -np.cos(a), np.zeros_like(a)]
    y = np.cross(z, x)
    return quat.from_matrix(np.stack([x, y, z], axis=1))


def synthetic_data(ni: int = 10, nj: int = 6, n_classes: int = 60, seed: int = 0, truth: bool = True,
                   settings: tuple[tuple[int, int], ...] = ((2, 0), (3, 1)),
                   filter_params: FilterParams = FilterParams(min_poses=4, block=2), delta: int = 1,
                   dataset: str = "synthetic") -> ReportData:
    rng = np.random.default_rng(seed)
    pose = np.arange(ni * nj)
    gi, gj = pose % ni, pose // ni
    x, y = 1.0 + 0.25 * gi, 2.0 + 0.25 * gj
    yaws = (0.0, 180.0)
    img_pose = np.repeat(pose, len(yaws))
    img_yaw = np.tile(yaws, len(pose))
    images = [f"p{p:03d}_h{int(a):03d}.png" for p, a in zip(img_pose, img_yaw)]
    poses = pa.table({"image": images, "pose": img_pose.astype(np.int32),
                      "grid_i": gi[img_pose].astype(np.int32), "grid_j": gj[img_pose].astype(np.int32),
                      "x": x[img_pose], "y": y[img_pose], "yaw_deg": img_yaw})

    rows_pose, rows_class = [], []
    for c in range(n_classes):  # rectangles of 1..ni/2 x 1..nj/2 cells
        w, h = rng.integers(1, ni // 2 + 1), rng.integers(1, nj // 2 + 1)
        i0, j0 = rng.integers(0, ni - w + 1), rng.integers(0, nj - h + 1)
        inside = (gi >= i0) & (gi < i0 + w) & (gj >= j0) & (gj < j0 + h)
        rows_pose.append(pose[inside])
        rows_class.append(np.full(inside.sum(), 10 * c + 7))  # class ids need not be dense
    vis_pose, vis_class = np.concatenate(rows_pose), np.concatenate(rows_class)
    visibility = pa.table({"pose": vis_pose.astype(np.int32), "class": vis_class.astype(np.int32)})

    res = filter_visibility(gi, gj, vis_pose, vis_class, filter_params)
    filtered = pa.table({"pose": pose[res["pose_index"]].astype(np.int32),
                         "class": res["class"].astype(np.int32)})
    kept = res["reason"] == ""
    stats = pa.table({"class": res["stats_class"].astype(np.int32),
                      "area_before": res["area_before"].astype(np.int32),
                      "area_after": res["area_after"].astype(np.int32),
                      "kept": pa.array(kept),
                      "reason": pa.array([r or None for r in res["reason"]], pa.string())})
    reasons, counts = np.unique(res["reason"][~kept], return_counts=True)
    area = res["area_after"][kept]
    filtering = {"classes_before": int(len(kept)), "classes_after": int(kept.sum()),
                 "dropped": {str(r): int(n) for r, n in zip(reasons, counts)},
                 "region_poses_mean": float(area.mean()) if len(area) else None,
                 "region_poses_median": float(np.median(area)) if len(area) else None,
                 "thesis": {"classes_before": 897, "classes_after": 554, "region_poses_mean": 33,
                            "region_poses_median": 23}}

    world, classes = visibility_world(grid_adjacency(gi, gj, 4), np.c_[x, y], res["pose_index"], res["class"])
    regions, decomposition, landmarks = {}, [], {}
    for k, eps in settings:
        dec = decompose(world, "B.2", k, eps, delta, np.random.default_rng(0))
        name = f"B.2_k{k}_e{eps}"
        regions[name] = regions_table(dec, pose, classes)
        decomposition.append(regions_summary(world, dec, "B.2", k, eps, delta))
        used = len(np.unique(np.concatenate(dec.features))) if dec.features else 0
        landmarks[name] = {"regions": len(dec.regions), "features": used, "bytes": 5000 + 300 * used,
                           "full_keypoints": 98765, "full_bytes": 12_345_678,
                           "feature_ratio": used / 98765, "byte_ratio": (5000 + 300 * used) / 12_345_678}

    n_img = len(images)
    features = pa.table({"image": np.repeat(images, rng.integers(50, 150, n_img)).tolist()})
    methods = {"ours": 0.05, "colmap_incremental": 0.02, "colmap_global": 0.03}
    if truth:
        methods["truth"] = 0.01
    fitted = []
    q = _headings_quaternion(img_yaw)
    for m, noise in methods.items():
        registered = rng.random(n_img) > (0.0 if m == "truth" else 0.2)
        c = np.c_[x[img_pose], y[img_pose], np.zeros(n_img)] + rng.normal(0, noise, (n_img, 3))
        c[~registered] = np.nan
        fitted.append(pa.table({"image": images, "method": [m] * n_img,
                                **{f"q{a}_cam_from_world": np.where(registered, q[:, n], np.nan)
                                   for n, a in enumerate("wxyz")},
                                "center_x": c[:, 0], "center_y": c[:, 1], "center_z": c[:, 2],
                                "registered": registered}))
    reference = "truth" if truth else "colmap_incremental"
    poses_metrics = {"images": n_img,
                     "ours": {"registered": 101, "compared": 99, "rot_err_deg_median": 1.234,
                              "rot_err_deg_max": 5.678, "pos_err_m_median": 0.0456, "seconds": 12.5,
                              "reference": reference},
                     "colmap_incremental": {"registered": 102, "compared": 98, "rot_err_deg_median": 0.321,
                                            "rot_err_deg_max": 2.5, "pos_err_m_median": 0.0123,
                                            "seconds": 45.5, "reference": "truth" if truth else "ours"},
                     "colmap_global": {"registered": 103, "compared": 97, "rot_err_deg_median": 0.432,
                                       "rot_err_deg_max": 3.5, "pos_err_m_median": 0.0234, "seconds": 30.25,
                                       "reference": reference,
                                       "models": [{"model": 0, "component": 0, "registered": 60,
                                                   "compared": 57, "rot_err_deg_median": 0.412,
                                                   "rot_err_deg_max": 3.5, "pos_err_m_median": 0.0222},
                                                  {"model": 1, "component": 1, "registered": 43,
                                                   "compared": 40, "rot_err_deg_median": 0.456,
                                                   "rot_err_deg_max": 1.75, "pos_err_m_median": 0.0245}]},
                     "speedup_vs_colmap_incremental": 3.64}
    metrics = {"classes": CLASSES_METRICS | (TRUTH_METRICS if truth else {}), "poses": poses_metrics,
               "filtering": filtering, "decomposition": decomposition, "landmarks": landmarks}
    benchmarks = {"render.tsv": 1.5, "features/chunk_0.tsv": 2.25, "features/chunk_1.tsv": 3.5,
                  "classes/match_0.tsv": 4.0, "classes/gather.tsv": 0.75} | {
        f"regions/{s}.tsv": 0.125 for s in regions}
    return ReportData(dataset=dataset, metrics=metrics, poses=poses, features=features,
                      fitted=pa.concat_tables(fitted), filter_stats=stats, visibility=visibility,
                      visibility_filtered=filtered, regions=regions, benchmarks=benchmarks)
