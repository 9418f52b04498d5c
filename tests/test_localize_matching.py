"""Descriptor matching: ratio test, several descriptors per point, one match per point, FLANN."""

import numpy as np
from localize_scenes import descriptors

from landmarkdb.localize.matching import DescriptorIndex, match


def test_ratio_test_and_same_point_neighbours():
    rng = np.random.default_rng(0)
    db = descriptors(50, rng)
    point = np.arange(50)
    q = np.r_[db[:10] + rng.normal(0, 5, (10, 128)), ((db[20] + db[21]) / 2)[None]].astype(np.float32)
    m = match(q, db, point, 0.8)
    assert m.keypoint.tolist() == list(range(10)) and m.descriptor.tolist() == list(range(10))
    # the ambiguous query (between points 20 and 21) is rejected, unless both are one point
    point2 = point.copy()
    point2[21] = 20
    m2 = match(q, db, point2, 0.8)
    assert 10 in m2.keypoint.tolist()


def test_one_match_per_point_the_nearest():
    rng = np.random.default_rng(1)
    db = descriptors(30, rng)
    q = np.stack([db[5] + rng.normal(0, 8, 128), db[5] + rng.normal(0, 2, 128)])
    m = match(q.astype(np.float32), db, np.arange(30), 0.9)
    assert m.keypoint.tolist() == [1] and m.descriptor.tolist() == [5]


def test_flann_index_is_reproducible_and_close_to_exact():
    rng = np.random.default_rng(2)
    db = descriptors(3000, rng)
    q = (db[rng.choice(3000, 200, replace=False)] + rng.normal(0, 10, (200, 128))).astype(np.float32)
    exact = DescriptorIndex(db, np.arange(3000)).match(q, 0.8, exact_max=10 ** 6)
    a = DescriptorIndex(db, np.arange(3000)).match(q, 0.8, exact_max=100, checks=64)
    b = DescriptorIndex(db, np.arange(3000)).match(q, 0.8, exact_max=100, checks=64)
    assert a.keypoint.tolist() == b.keypoint.tolist() and a.descriptor.tolist() == b.descriptor.tolist()
    agree = len(set(zip(a.keypoint.tolist(), a.descriptor.tolist()))
                & set(zip(exact.keypoint.tolist(), exact.descriptor.tolist())))
    assert agree >= 0.8 * len(exact)
