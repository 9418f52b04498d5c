"""Decomposition of dataset visibility and the landmark database built from it."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from landmarkdb.decomposition import check_decomposition, decompose
from landmarkdb.features import DESCRIPTOR_SIZE, features_table
from landmarkdb.landmarks import build, observations, representative
from landmarkdb.pose_graph import grid_adjacency
from landmarkdb.poses.tables import poses_table
from landmarkdb.regions import regions_summary, regions_table, visibility_world


def _grid(nx, ny):
    gi, gj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return gi.ravel(), gj.ravel()


def test_visibility_world_and_regions_table_use_dataset_ids():
    gi, gj = _grid(4, 3)
    pose_ids = np.arange(12) * 10 + 5  # dataset pose ids need not be 0..n-1
    # classes 100 and 300 are seen from every pose, class 200 from the left half only
    left = np.flatnonzero(gi < 2)
    pose_index = np.r_[np.arange(12), np.arange(12), left]
    class_id = np.r_[np.full(12, 100), np.full(12, 300), np.full(len(left), 200)]
    world, classes = visibility_world(grid_adjacency(gi, gj, 4), np.c_[gi, gj] * 0.25, pose_index, class_id)
    assert classes.tolist() == [100, 200, 300] and world.visibility.shape == (12, 3)
    dec = decompose(world, "B.2", k=2)
    assert check_decomposition(world, dec, 2, 0, 0) == []
    table = regions_table(dec, pose_ids, classes)
    assert sorted(table.column("pose").to_pylist()) == sorted(pose_ids.tolist())
    assert set(map(tuple, table.column("features").to_pylist())) <= {(100, 300), (100, 200), (200, 300)}
    entry = regions_summary(world, dec, "B.2", 2, 0, 0)
    assert entry["regions"] == len(dec) and entry["coverage"] == 1.0


def test_representative_is_the_member_closest_to_the_mean():
    d = np.array([[0] * 128, [10] * 128, [12] * 128, [200] * 128], np.uint8)
    assert np.array_equal(representative(d), d[2])  # mean 55.5: member 12 is nearest


def _features(image: str, xy: list[tuple[float, float]], desc: np.ndarray) -> pa.Table:
    kp = np.c_[np.array(xy, float), np.ones((len(xy), 3)), np.zeros(len(xy))]
    return features_table(image, kp, desc)


def test_landmarks_pick_two_far_views_that_see_all_features():
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (2, DESCRIPTOR_SIZE), dtype=np.uint8)
    images = ["a.png", "b.png", "c.png", "d.png"]  # poses 0..3 at x = 0, 1, 2, 3
    feats, cls_rows = [], []
    for p, name in enumerate(images):
        sees = [0, 1] if name != "d.png" else [0]  # d sees only class 0
        feats.append(_features(name, [(10.0 + p, 20.0 + c) for c in sees], base[sees]))
        cls_rows += [(name, i, p, c) for i, c in enumerate(sees)]
    features = pa.concat_tables(feats)
    classes = pa.table({"image": [r[0] for r in cls_rows], "keypoint": pa.array([r[1] for r in cls_rows], pa.int32()),
                        "pose": pa.array([r[2] for r in cls_rows], pa.int32()),
                        "class": pa.array([r[3] for r in cls_rows], pa.int32())})
    regions = pa.table({"region": pa.array([0] * 4, pa.int32()), "pose": pa.array([0, 1, 2, 3], pa.int32()),
                        "features": pa.array([[0, 1]] * 4, pa.list_(pa.int32()))})
    fitted = poses_table("ours", images, np.full((4, 4), 0.5), np.full((4, 3), 0.5),
                         np.ones(4, dtype=bool))
    obs = observations(classes, features)
    assert obs.num_rows == 7
    db = build(regions, obs, {p: (float(p), 0.0) for p in range(4)}, fitted)
    assert db.num_rows == 4  # 2 views x 2 features
    assert sorted(set(db.column("image").to_pylist())) == ["a.png", "c.png"]  # farthest pair seeing both
    x = db.column("x").to_pylist()
    assert None not in x and x[0] == 10.0 and x[2] == 12.0
    desc = np.asarray(db.column("descriptor").combine_chunks().flatten()).reshape(-1, DESCRIPTOR_SIZE)
    assert np.array_equal(desc[0], base[0]) and np.array_equal(desc[1], base[1])
    assert db.column("pose_unregistered_reason").null_count == db.num_rows
    # a model view whose image the fit did not register: null pose (never NaN) and the reason
    reason = np.array([None, None, "position: no pair", None], dtype=object)
    unfitted = poses_table("ours", images, np.full((4, 4), 0.5), np.full((4, 3), 0.5),
                           reason == None, reason)  # noqa: E711
    db = build(regions, obs, {p: (float(p), 0.0) for p in range(4)}, unfitted)
    at_c = np.asarray(db.column("image").to_pylist()) == "c.png"
    assert at_c.any() and db.column("center_x").filter(pa.array(at_c)).null_count == at_c.sum()
    assert set(db.column("pose_unregistered_reason").filter(pa.array(at_c)).to_pylist()) == {
        "position: no pair"}
    assert not np.isnan(db.column("center_x").to_numpy(zero_copy_only=False)[~at_c]).any()
