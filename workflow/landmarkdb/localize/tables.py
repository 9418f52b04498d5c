"""Parquet in and out of the localize stage (the edge of the scripts; the rest is pure)."""

from __future__ import annotations

import pyarrow as pa
import pyarrow.compute as pc

from ..artifacts import read_parquet
from ..classes.tables import check_same_rows
from ..dataset import read_poses
from ..errors import InputError


def read_point_inputs(classes_path: str, features_path: str, fitted_path: str, poses_path: str,
                      snap: float | None) -> tuple[pa.Table, pa.Table, pa.Table, list[str]]:
    """(classes, features, fitted poses of method ours, image names) for the 3-D points; classes
    and features must share their rows, as the classes stage writes them."""
    classes = read_parquet(classes_path, columns=["image", "keypoint", "pose", "class"])
    features = read_parquet(features_path, columns=["image", "keypoint", "x", "y", "size", "angle"])
    check_same_rows(classes, features, classes_path)
    fitted = read_parquet(fitted_path)
    fitted = fitted.filter(pc.equal(fitted.column("method"), "ours"))
    return classes, features, fitted, read_poses(poses_path, snap).column("image").to_pylist()


ESTIMATES_SCHEMA = pa.schema([
    ("query", pa.int32()),                 # query index (query set order)
    ("pose", pa.int32()),                  # the query's pose id in queries/poses.csv
    ("protocol", pa.string()),             # rig | single
    ("x", pa.float64()),                   # estimate (m; NaN: no pose)
    ("y", pa.float64()),
    ("yaw_deg", pa.float64()),             # estimated base yaw (deg)
    ("success", pa.bool_()),               # a pose was accepted
    ("region", pa.int32()),                # region chosen (-1: none or not a region database)
    ("region_has_nearest", pa.bool_()),    # the chosen region holds the query's nearest grid pose
    ("matches", pa.int32()),               # ratio-test matches (all images, whole search)
    ("inliers", pa.int32()),               # inliers of the accepted pose
    ("candidates", pa.int32()),            # pose hypotheses solved
    ("descriptors_searched", pa.int64()),  # database descriptors matched against
    ("bytes_touched", pa.int64()),         # payload bytes of the points and descriptors searched
    ("prior_used", pa.bool_()),            # on-line: the prior search gave the pose (no fallback)
])  # each query's wall and CPU time (matching and pose) are in the sidecar <table>.seconds.json
SECONDS_MEANING = ("seconds: wall seconds of each query (matching and pose), cpu_seconds: its process "
                   "CPU seconds (one thread), in the table's row order")


def read_query_features(features_path: str, images: list[str], offsets_deg, query_of_image,
                        n_queries: int):
    """The :class:`localizer.Query` of every query from queries/features.parquet."""
    from ..poses.tables import keypoint_descriptors, keypoint_xy
    from .localizer import Query

    features = read_parquet(features_path, columns=["image", "keypoint", "x", "y", "descriptor"])
    xy = keypoint_xy(features, images, features_path)
    desc = keypoint_descriptors(features, images, features_path)
    members: list[list[int]] = [[] for _ in range(n_queries)]
    for i, q in enumerate(query_of_image):
        members[int(q)].append(i)
    return [Query(tuple(xy[i] for i in m), tuple(desc[i] for i in m),
                  tuple(float(offsets_deg[i]) for i in m)) for m in members]


def estimates_table(pose, protocol, estimates, region_has_nearest) -> pa.Table:
    """Per-query rows of localization/<method>.parquet (ESTIMATES_SCHEMA)."""
    e = estimates
    cols = {
        "query": list(range(len(e))), "pose": [int(p) for p in pose], "protocol": list(protocol),
        "x": [r.x for r in e], "y": [r.y for r in e], "yaw_deg": [r.yaw_deg for r in e],
        "success": [bool(r.success) for r in e], "region": [int(r.region) for r in e],
        "region_has_nearest": list(region_has_nearest),
        "matches": [int(r.n_matches) for r in e], "inliers": [int(r.n_inliers) for r in e],
        "candidates": [int(r.candidates) for r in e],
        "descriptors_searched": [int(r.descriptors_searched) for r in e],
        "bytes_touched": [int(r.bytes_touched) for r in e],
        "prior_used": [bool(r.prior_used) for r in e],
    }
    return pa.table(cols, schema=ESTIMATES_SCHEMA)


def camera_height(fitted: pa.Table) -> float:
    """The database cameras' height in the fitted frame (poses.parquet): median centre z of the
    images method ours registered (the planar solver's known height)."""
    import numpy as np

    reg = fitted.filter(pc.and_(pc.equal(fitted.column("method"), "ours"), fitted.column("registered")))
    if reg.num_rows == 0:
        raise InputError("poses.parquet", "no registered image of method ours")
    return float(np.median(np.asarray(reg.column("center_z"))))


def nearest_grid_pose(pose_ids, pose_xy, xy):
    """Pose id of the database pose nearest to each query position (-1 where it is NaN)."""
    import numpy as np
    from scipy.spatial import cKDTree

    xy = np.asarray(xy, np.float64)
    out = np.full(len(xy), -1, np.int64)
    ok = np.isfinite(xy).all(axis=1)
    if ok.any():
        out[ok] = np.asarray(pose_ids)[cKDTree(pose_xy).query(xy[ok])[1]]
    return out
