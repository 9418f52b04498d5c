"""Arrow tables in and out of the poses stage: keypoints, classes, pairs, poses, ground truth.

Images are indexed in poses.csv order. Quaternions are (w, x, y, z), which the column names say.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ..classes.tables import descriptor_matrix
from ..errors import InputError
from .motion import HOMOGRAPHY, Correspondences, PairEstimates

QUAT_CFW = ["qw_cam_from_world", "qx_cam_from_world", "qy_cam_from_world", "qz_cam_from_world"]
CENTRE = ["center_x", "center_y", "center_z"]
QUAT_BA = ["qw_b_from_a", "qx_b_from_a", "qy_b_from_a", "qz_b_from_a"]
T_BA = ["tx_b_from_a", "ty_b_from_a", "tz_b_from_a"]
MODELS = ("essential", "homography")  # indexed by motion.ESSENTIAL, motion.HOMOGRAPHY

# pairs.parquet: one row per motion hypothesis of a candidate pair, with its matches and inliers
PAIRS_SCHEMA = pa.schema(
    [("pair", pa.int32()), ("model", pa.string()), ("image_a", pa.string()), ("image_b", pa.string()),
     ("pose_a", pa.int32()), ("pose_b", pa.int32()), ("matches", pa.int32()), ("inliers", pa.int32()),
     ("inlier_ratio", pa.float64()), ("rms_sampson_px", pa.float64()), ("weight", pa.float64())]
    + [(c, pa.float64()) for c in QUAT_BA + T_BA]
    + [("keypoint_a", pa.list_(pa.int32())), ("keypoint_b", pa.list_(pa.int32())),
       ("inlier", pa.list_(pa.bool_()))])
# poses.parquet (and poses/<method>.parquet): one row per image and method, null where unregistered
POSES_SCHEMA = pa.schema(
    [("image", pa.string()), ("method", pa.string())]
    + [(c, pa.float64()) for c in QUAT_CFW + CENTRE]
    + [("registered", pa.bool_()), ("model", pa.int32()), ("unregistered_reason", pa.string())])


def image_index(column: pa.ChunkedArray | pa.Array, names: list[str], source: str) -> np.ndarray:
    """Index in ``names`` of every value of an image-name column; InputError for unknown names."""
    idx = pc.index_in(column, value_set=pa.array(names)).to_numpy(zero_copy_only=False)
    bad = np.isnan(idx.astype(np.float64))
    if bad.any():
        first = column.to_pylist()[int(np.argmax(bad))]
        raise InputError(source, f"column 'image': {int(bad.sum())} row(s) name images not in "
                                 f"poses.csv, e.g. {first!r}")
    return idx.astype(np.int64)


def keypoint_xy(features: pa.Table, names: list[str], source: str) -> list[np.ndarray]:
    """Per image, (N_i, 2) pixel positions indexed by keypoint (NaN for missing indices)."""
    img = image_index(features.column("image"), names, source)
    kp = np.asarray(features.column("keypoint"), dtype=np.int64)
    if np.any(kp < 0):
        raise InputError(source, "column 'keypoint' has negative values")
    xy = np.c_[np.asarray(features.column("x")), np.asarray(features.column("y"))]
    out = []
    for i in range(len(names)):
        rows = np.flatnonzero(img == i)
        arr = np.full((int(kp[rows].max(initial=-1)) + 1, 2), np.nan)
        arr[kp[rows]] = xy[rows]
        out.append(arr)
    return out


def keypoint_descriptors(features: pa.Table, names: list[str], source: str) -> list[np.ndarray]:
    """Per image, (N_i, 128) float32 descriptors indexed by keypoint; InputError unless every
    image's keypoints are numbered 0..N_i − 1 (as the features stage writes them)."""
    img = image_index(features.column("image"), names, source)
    kp = np.asarray(features.column("keypoint"), dtype=np.int64)
    desc = descriptor_matrix(features, source)
    order = np.lexsort((kp, img))
    ptr = np.searchsorted(img[order], np.arange(len(names) + 1))
    out = []
    for i in range(len(names)):
        rows = order[ptr[i]:ptr[i + 1]]
        if not np.array_equal(kp[rows], np.arange(len(rows))):
            raise InputError(source, f"image {names[i]!r}: keypoints are not numbered 0..N-1")
        out.append(desc[rows].astype(np.float32))
    return out


def class_rows(classes: pa.Table, names: list[str], source: str
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(image index, keypoint, class) per classified keypoint; class −1 where excluded (null)."""
    img = image_index(classes.column("image"), names, source)
    kp = np.asarray(classes.column("keypoint"), dtype=np.int64)
    cls = classes.column("class").fill_null(-1).to_numpy().astype(np.int64)
    return img, kp, cls


def pairs_table(names: list[str], pose_ids: np.ndarray, corr: Correspondences,
                est: PairEstimates) -> pa.Table:
    """pairs.parquet: one row per motion hypothesis of a candidate pair (``pair`` numbers the
    pairs; ``model`` says essential or homography), with the pair's raw matches and inliers."""
    names_arr = np.asarray(names, dtype=object)
    k = est.pair
    a, b = corr.a[k], corr.b[k]
    counts = np.diff(corr.ptr)
    rows = np.concatenate([np.arange(corr.ptr[p], corr.ptr[p + 1]) for p in k.tolist()]
                          or [np.zeros(0, np.int64)])
    offsets = pa.array(np.r_[0, np.cumsum(counts[k])].astype(np.int32))
    cols = {
        "pair": pa.array(k.astype(np.int32)),
        "model": pa.array(np.asarray(MODELS, dtype=object)[est.model], pa.string()),
        "image_a": pa.array(names_arr[a], pa.string()),
        "image_b": pa.array(names_arr[b], pa.string()),
        "pose_a": pa.array(pose_ids[a].astype(np.int32)),
        "pose_b": pa.array(pose_ids[b].astype(np.int32)),
        "matches": pa.array(counts[k].astype(np.int32)),
        "inliers": pa.array(est.inliers[k].astype(np.int32)),
        "inlier_ratio": pa.array(est.inlier_ratio[k]),
        "rms_sampson_px": pa.array(est.rms_sampson_px[k]),
        "weight": pa.array(est.weight[k]),
    }
    cols |= {c: pa.array(est.q_b_from_a[:, j]) for j, c in enumerate(QUAT_BA)}
    cols |= {c: pa.array(est.t_b_from_a[:, j]) for j, c in enumerate(T_BA)}
    cols["keypoint_a"] = pa.ListArray.from_arrays(offsets, pa.array(corr.keypoint_a[rows]))
    cols["keypoint_b"] = pa.ListArray.from_arrays(offsets, pa.array(corr.keypoint_b[rows]))
    cols["inlier"] = pa.ListArray.from_arrays(offsets, pa.array(est.inlier[rows]))
    return pa.table(cols, schema=PAIRS_SCHEMA)


def read_pairs(table: pa.Table, names: list[str], source: str) -> dict[str, np.ndarray | list]:
    """Arrays of pairs.parquet: per hypothesis a, b (image indices), pair, homography (bool),
    q_b_from_a, t_b_from_a, weight; per pair (first row of each) pair_a, pair_b, matches."""
    a = image_index(table.column("image_a"), names, source)
    b = image_index(table.column("image_b"), names, source)
    pair = np.asarray(table.column("pair"), dtype=np.int64)
    col = lambda c: np.asarray(table.column(c), dtype=np.float64)  # noqa: E731
    _, first = np.unique(pair, return_index=True)
    ka = table.column("keypoint_a").combine_chunks()
    kb = table.column("keypoint_b").combine_chunks()
    offsets = np.asarray(ka.offsets)
    flat_a, flat_b = np.asarray(ka.values), np.asarray(kb.values)
    matches = [np.c_[flat_a[offsets[r]:offsets[r + 1]], flat_b[offsets[r]:offsets[r + 1]]]
               for r in first.tolist()]
    return {
        "a": a, "b": b, "pair": pair,
        "homography": np.asarray(table.column("model").to_pylist()) == MODELS[HOMOGRAPHY],
        "q_b_from_a": np.c_[tuple(col(c) for c in QUAT_BA)],
        "t_b_from_a": np.c_[tuple(col(c) for c in T_BA)],
        "weight": col("weight"),
        "pair_a": a[first], "pair_b": b[first], "matches": matches,
    }


def read_pair_inliers(table: pa.Table, names: list[str], source: str
                      ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Per estimated pair (weight > 0) of pairs.parquet: image indices a, b and its inlier
    matches as (m, 2) keypoint indices (shared by the pair's hypotheses: one row read)."""
    pair = np.asarray(table.column("pair"), dtype=np.int64)
    _, first = np.unique(pair, return_index=True)
    first = first[np.asarray(table.column("weight"))[first] > 0]
    rows = table.take(pa.array(first))
    a = image_index(rows.column("image_a"), names, source)
    b = image_index(rows.column("image_b"), names, source)
    ka, kb, inl = (rows.column(c).combine_chunks() for c in ("keypoint_a", "keypoint_b", "inlier"))
    off = np.asarray(ka.offsets)
    flat = np.c_[np.asarray(ka.values), np.asarray(kb.values)]
    mask = np.asarray(inl.values, dtype=bool)
    return a, b, [flat[off[k]:off[k + 1]][mask[off[k]:off[k + 1]]] for k in range(len(a))]


def poses_table(method: str, names: list[str], q_cam_from_world: np.ndarray,
                centres: np.ndarray, registered: np.ndarray,
                reason: np.ndarray | None = None, model: np.ndarray | None = None) -> pa.Table:
    """Rows of poses.parquet for one method: null pose where not registered, and in
    ``unregistered_reason`` why (the method's reason, else "not registered by <method>");
    ``model`` numbers the method's separate models, each in its own gauge (COLMAP builds one or
    more per image-graph component; 0 for a method with one), null where not registered."""
    n = len(names)
    registered = np.asarray(registered, dtype=bool)
    if reason is None:
        reason = np.where(registered, None, f"not registered by {method}")
    cols = {"image": pa.array(names, pa.string()),
            "method": pa.array([method] * n, pa.string())}
    cols |= {c: pa.array(q_cam_from_world[:, k], mask=~registered)
             for k, c in enumerate(QUAT_CFW)}
    cols |= {c: pa.array(centres[:, k], mask=~registered) for k, c in enumerate(CENTRE)}
    cols["registered"] = pa.array(registered)
    cols["model"] = pa.array(np.zeros(n, np.int32) if model is None
                             else np.asarray(model, np.int32), mask=~registered)
    cols["unregistered_reason"] = pa.array([None if r else x for r, x in
                                            zip(registered.tolist(), list(reason))], pa.string())
    return pa.table(cols, schema=POSES_SCHEMA)


def read_reason(table: pa.Table, names: list[str], source: str) -> np.ndarray | None:
    """``unregistered_reason`` of a one-method poses table in ``names`` order (None = registered);
    None for a table written before the column existed (``poses_table`` then says why)."""
    if "unregistered_reason" not in table.column_names:
        return None
    idx = image_index(table.column("image"), names, source)
    out = np.full(len(names), None, dtype=object)
    out[idx] = table.column("unregistered_reason").to_pylist()
    return out


def read_method(table: pa.Table, names: list[str], source: str
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_cam_from_world, centres, registered) of a one-method poses table, in ``names`` order."""
    idx = image_index(table.column("image"), names, source)
    n = len(names)
    q, c, reg = np.full((n, 4), np.nan), np.full((n, 3), np.nan), np.zeros(n, dtype=bool)
    q[idx] = np.c_[tuple(_floats(table.column(k)) for k in QUAT_CFW)]
    c[idx] = np.c_[tuple(_floats(table.column(k)) for k in CENTRE)]
    reg[idx] = np.asarray(table.column("registered"))
    return q, c, reg


def read_models(table: pa.Table, names: list[str], source: str) -> np.ndarray:
    """The ``model`` column of a one-method poses table in ``names`` order (−1 = unregistered;
    0 for every registered image of a table written before the column existed)."""
    idx = image_index(table.column("image"), names, source)
    reg = np.asarray(table.column("registered"))
    out = np.full(len(names), -1, dtype=np.int64)
    model = (table.column("model").fill_null(-1).to_numpy() if "model" in table.column_names
             else np.zeros(table.num_rows, np.int64))
    out[idx] = np.where(reg, model, -1)
    return out


def _floats(column: pa.ChunkedArray) -> np.ndarray:
    """A float column as numpy, null as NaN."""
    return column.to_numpy(zero_copy_only=False).astype(np.float64)


def read_truth(cameras: pa.Table, names: list[str], source: str
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ground truth of gt/cameras.parquet (qw..qz of cam_from_world, center_x..z)."""
    idx = image_index(cameras.column("image"), names, source)
    n = len(names)
    q, c, reg = np.full((n, 4), np.nan), np.full((n, 3), np.nan), np.zeros(n, dtype=bool)
    q[idx] = np.c_[tuple(np.asarray(cameras.column(k)) for k in ("qw", "qx", "qy", "qz"))]
    c[idx] = np.c_[tuple(np.asarray(cameras.column(k)) for k in CENTRE)]
    reg[idx] = True
    return q, c, reg
