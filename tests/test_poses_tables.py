"""Tables of the poses stage: pairs.parquet and poses.parquet round trips, bad input."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
from synthetic_views import make_views

from landmarkdb.errors import InputError
from landmarkdb.poses.motion import class_correspondences, estimate_pairs
from landmarkdb.poses.tables import (QUAT_CFW, image_index, keypoint_descriptors, keypoint_xy,
                                     pairs_table, poses_table, read_method, read_pairs)


def test_pairs_table_round_trip():
    views = make_views(np.random.default_rng(0), grid=(3, 2), headings=(0.0,), noise_px=0.3)
    img, kp, cls = views.class_rows()
    corr = class_correspondences(img, kp, cls, views.pose_of_image, 20, 0)
    est = estimate_pairs(corr, views.xy, views.K, method="accurate", threshold_px=1.0,
                         confidence=0.999, max_iters=1000, sigma0_px=0.25,
                         homography_ratio=0.8)
    names = [f"im{i}.png" for i in range(views.n_images)]
    table = pairs_table(names, np.arange(views.n_images) * 10, corr, est)
    assert table.num_rows == len(est.pair)
    assert set(table.column("model").to_pylist()) <= {"essential", "homography"}
    back = read_pairs(table, names, "pairs.parquet")
    assert np.array_equal(back["pair_a"], corr.a) and np.array_equal(back["pair_b"], corr.b)
    for k in range(len(corr)):
        assert np.array_equal(back["matches"][k], np.c_[corr.matches(k)])
    assert np.array_equal(back["a"], corr.a[est.pair])
    assert np.allclose(back["q_b_from_a"], est.q_b_from_a)
    assert np.allclose(back["weight"], est.weight[est.pair])
    assert table.column("pose_a").to_pylist()[0] == 10 * corr.a[0]


def test_poses_table_round_trip_and_unknown_images():
    names = ["a.png", "b.png", "c.png"]
    q = np.array([[1.0, 0, 0, 0], [np.nan] * 4, [0, 1.0, 0, 0]])
    c = np.array([[0.0, 1, 2], [np.nan] * 3, [3, 4, 5]])
    reg = np.array([True, False, True])
    table = poses_table("ours", names, q, c, reg)
    assert table.column_names[2:6] == QUAT_CFW
    q2, c2, reg2 = read_method(table.take([2, 0, 1]), names, "poses")
    assert np.array_equal(reg2, reg)
    assert np.allclose(q2[reg], q[reg]) and np.allclose(c2[reg], c[reg])
    with pytest.raises(InputError, match="not in poses.csv"):
        image_index(pa.chunked_array([["a.png", "zzz.png"]]), names, "pairs.parquet")


def test_keypoint_positions_by_index():
    features = pa.table({"image": ["b", "a", "a"], "keypoint": [0, 1, 0],
                         "x": [5.0, 3.0, 1.0], "y": [6.0, 4.0, 2.0]})
    xy = keypoint_xy(features, ["a", "b"], "features.parquet")
    assert xy[0].tolist() == [[1.0, 2.0], [3.0, 4.0]] and xy[1].tolist() == [[5.0, 6.0]]


def test_keypoint_descriptors_by_index_and_numbering_checked():
    flat = pa.array(np.arange(3 * 128, dtype=np.uint8) % 251, pa.uint8())
    descriptor = pa.FixedSizeListArray.from_arrays(flat, 128)
    features = pa.table({"image": ["b", "a", "a"], "keypoint": [0, 1, 0],
                         "descriptor": descriptor})
    desc = keypoint_descriptors(features, ["a", "b"], "features.parquet")
    rows = np.asarray(flat).reshape(3, 128).astype(np.float32)
    assert desc[0].dtype == np.float32 and desc[0].shape == (2, 128)
    assert np.array_equal(desc[0], rows[[2, 1]]) and np.array_equal(desc[1], rows[[0]])
    gap = features.set_column(1, "keypoint", pa.array([0, 2, 0]))
    with pytest.raises(InputError, match="not numbered 0..N-1"):
        keypoint_descriptors(gap, ["a", "b"], "features.parquet")
