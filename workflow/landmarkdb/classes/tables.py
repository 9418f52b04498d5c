"""Arrow tables in and out of the classes stage: features by pose, matches, classes, visibility.

Feature index f everywhere is the row of ``features.parquet``; pose index p is the position of a
pose in the sorted unique pose ids of ``poses.csv`` (the row of the pose graph).
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import scipy.sparse as sp

from ..dataset import image_pose_index, unique_poses
from .equivalence import REASONS, Classes, Matches
from ..errors import InputError
from ..features import DESCRIPTOR_SIZE, descriptors
from ..pose_graph import PositionGraph, pose_adjacency

MATCHES_SCHEMA = pa.schema([
    ("f", pa.int64()),  # feature row in features.parquet
    ("g", pa.int64()),
    ("mutual", pa.bool_()),  # True: f < g are mutual nearest neighbours; False: one-way f -> g
    ("sqdist", pa.float64()),  # squared descriptor distance
])
CLASSES_SCHEMA = pa.schema([
    ("image", pa.string()),
    ("keypoint", pa.int32()),
    ("pose", pa.int32()),
    ("component", pa.int32()),  # connected component of mutual matches (kept or not)
    ("class", pa.int32()),  # retained class id, null when excluded
    ("excluded", pa.dictionary(pa.int8(), pa.string())),  # exclusion reason, null when retained
])
VISIBILITY_SCHEMA = pa.schema([("pose", pa.int32()), ("class", pa.int32())])


def pose_graph(poses: pa.Table, connectivity: int, graph: PositionGraph | None = None
               ) -> tuple[np.ndarray, sp.csr_array]:
    """Sorted unique pose ids of a poses table and their adjacency: the grid of ``connectivity``,
    or the position graph ``graph``."""
    up = unique_poses(poses)
    adjacency = pose_adjacency(up["grid_i"], up["grid_j"], np.c_[up["x"], up["y"]], connectivity, graph)
    return up["pose"].astype(np.int64), adjacency


def feature_image_rows(feature_image: np.ndarray, poses: pa.Table, source: str) -> np.ndarray:
    """Row of poses.csv of every feature's image; InputError for images not in poses.csv."""
    lookup = {name: row for row, name in enumerate(poses.column("image").to_pylist())}
    unique, inverse = np.unique(np.asarray(feature_image, dtype=object), return_inverse=True)
    missing = [n for n in unique if n not in lookup]
    if missing:
        raise InputError(source, f"column 'image': {len(missing)} image(s) not in poses.csv, "
                                 f"e.g. {missing[0]!r}")
    return np.array([lookup[n] for n in unique], dtype=np.int64)[inverse]


def feature_poses(feature_image: np.ndarray, poses: pa.Table, source: str) -> np.ndarray:
    """Pose index (into the sorted pose ids of :func:`pose_graph`) of every feature (the panorama
    of its pose); InputError for unknown images."""
    return image_pose_index(poses)[feature_image_rows(feature_image, poses, source)]


def check_same_rows(classes: pa.Table, features: pa.Table, source: str) -> None:
    """classes.parquet (``source``) must have the rows of features.parquet, as the classes stage
    writes them."""
    if not (classes.column("image").equals(features.column("image"))
            and classes.column("keypoint").equals(features.column("keypoint"))):
        raise InputError(source, "rows do not match features.parquet (rerun the classes stage)")


def class_ids(classes: pa.Table, features: pa.Table, source: str) -> np.ndarray:
    """The retained class of every row of features.parquet (-1: none) from classes.parquet."""
    check_same_rows(classes, features, source)
    return classes.column("class").fill_null(-1).to_numpy().astype(np.int64)


def descriptor_matrix(features: pa.Table, source: str) -> np.ndarray:
    """(N, 128) uint8 descriptors of a features table; InputError if the column has another type."""
    col = features.column("descriptor")
    t = col.type
    if not (pa.types.is_fixed_size_list(t) and t.value_type == pa.uint8()
            and t.list_size == DESCRIPTOR_SIZE):
        raise InputError(source, f"column 'descriptor' must be fixed_size_list<uint8>[{DESCRIPTOR_SIZE}], "
                                 f"got {t}")
    if col.null_count:
        raise InputError(source, f"column 'descriptor' has {col.null_count} null value(s)")
    return np.ascontiguousarray(descriptors(features))


def matches_table(m: Matches) -> pa.Table:
    """One table of mutual and one-way matches."""
    return pa.table({
        "f": np.r_[m.mutual[:, 0], m.one_way[:, 0]],
        "g": np.r_[m.mutual[:, 1], m.one_way[:, 1]],
        "mutual": np.r_[np.ones(len(m.mutual), bool), np.zeros(len(m.one_way), bool)],
        "sqdist": np.r_[m.mutual_sqdist, m.one_way_sqdist],
    }, schema=MATCHES_SCHEMA)


def matches_from_table(t: pa.Table) -> Matches:
    """Inverse of :func:`matches_table`."""
    f, g = np.asarray(t.column("f")), np.asarray(t.column("g"))
    mutual, d2 = np.asarray(t.column("mutual")), np.asarray(t.column("sqdist"))
    return Matches.sorted(np.c_[f[mutual], g[mutual]], np.c_[f[~mutual], g[~mutual]],
                          d2[mutual], d2[~mutual])


def classes_table(features: pa.Table, pose_ids: np.ndarray, feature_pose: np.ndarray,
                  classes: Classes) -> pa.Table:
    """Per image feature: its pose, component, retained class (null if excluded) and reason."""
    codes = sorted(REASONS)
    reason_index = np.full(max(codes) + 1, -1, dtype=np.int8)
    reason_index[codes] = np.arange(len(codes))
    idx = reason_index[classes.reason]
    excluded = pa.DictionaryArray.from_arrays(
        pa.array(idx, type=pa.int8(), mask=idx < 0), pa.array([REASONS[c] for c in codes]))
    return pa.table({
        "image": features.column("image"),
        "keypoint": features.column("keypoint"),
        "pose": pa.array(pose_ids[feature_pose].astype(np.int32)),
        "component": pa.array(classes.component.astype(np.int32)),
        "class": pa.array(classes.class_id.astype(np.int32), mask=classes.class_id < 0),
        "excluded": excluded,
    }, schema=CLASSES_SCHEMA)


def visibility_table(pose_ids: np.ndarray, pose_index: np.ndarray, class_id: np.ndarray) -> pa.Table:
    """F_v in long form: one row per (pose id, retained class)."""
    return pa.table({"pose": pose_ids[pose_index].astype(np.int32),
                     "class": class_id.astype(np.int32)}, schema=VISIBILITY_SCHEMA)
