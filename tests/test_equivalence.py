"""Feature equivalence classes (SPEC §3.8): hand-made exclusion cases, oracles, table round trips."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.cluster.hierarchy import DisjointSet

from landmarkdb.classes import equivalence as eq
from landmarkdb.classes.tables import (classes_table, descriptor_matrix, feature_poses,
                                       matches_from_table, matches_table, pose_graph)
from landmarkdb.errors import InputError
from landmarkdb.pose_graph import graph_distances, grid_adjacency, pairs_within


def path_graph(n: int):
    return grid_adjacency(np.arange(n), np.zeros(n, dtype=int))


def run(desc_by_pose: list[list[int]], tau: float, eps: int):
    """Matches and classes of 1-D descriptors given per pose, on a path graph of the poses."""
    desc = np.array([d for pose in desc_by_pose for d in pose], dtype=np.uint8).reshape(-1, 1)
    pose = np.repeat(np.arange(len(desc_by_pose)), [len(p) for p in desc_by_pose])
    pairs = pairs_within(path_graph(len(desc_by_pose)), eps)
    matches = eq.match_class_pairs(desc, pose, len(desc_by_pose), pairs, tau)
    return matches, eq.equivalence_classes(pose, matches)


# --- hand-made cases, one per rule ----------------------------------------------------------

def test_mutual_matches_join_a_class_and_far_pairs_do_not():
    # pose 0: 10, 100; pose 1: 12, 160. 10<->12 mutual (d 2); 100 -> 160 is d 60 > tau
    _, c = run([[10, 100], [12, 160]], tau=20, eps=1)
    assert c.class_id[0] == c.class_id[2] >= 0
    assert len({c.class_id[1], c.class_id[3], c.class_id[0]}) == 3
    assert (c.reason == 0).all()


def test_asymmetric_nearest_neighbour_excludes_both_classes():
    # pose 0: a=10, b=20; pose 1: c=19. NN(a) = c (d 9) but NN(c) = b (d 1): a -> c is one-way
    m, c = run([[10, 20], [19]], tau=10, eps=1)
    assert m.one_way.tolist() == [[0, 2]]
    assert m.mutual.tolist() == [[1, 2]]
    assert (c.class_id == -1).all()
    assert (c.reason == eq.ASYMMETRIC).all()  # {a} as f, {b, c} through f' = c
    # with tau below d(a, c) the one-way relation disappears and both classes are kept
    m, c = run([[10, 20], [19]], tau=5, eps=1)
    assert len(m.one_way) == 0
    assert c.class_id[1] == c.class_id[2] >= 0 and c.class_id[0] >= 0


def test_two_features_of_one_pose_in_one_class_exclude_it_and_eps_limits_the_check():
    # path 0 - 1 - 2; pose 0: 0 and 12, pose 1: 4, pose 2: 8; tau 5.
    # 0<->4 (poses 0,1) and 4<->8 (1,2) are mutual; 12<->8 (0,2) needs eps >= 2.
    desc = [[0, 12], [4], [8]]
    _, c = run(desc, tau=5, eps=2)
    assert (c.class_id == -1).all()
    assert (c.reason == eq.SAME_POSE).all()
    assert len(set(c.component)) == 1
    # eps = 1 never compares poses 0 and 2: {0, 4, 8} and {12} survive
    _, c = run(desc, tau=5, eps=1)
    assert c.class_id[0] == c.class_id[2] == c.class_id[3] >= 0
    assert c.class_id[1] >= 0 and c.class_id[1] != c.class_id[0]


def test_exclusion_propagates_through_merges():
    # path 0-1-2: 10 (pose 0) <-> 11 (pose 1) <-> 12 (pose 2); pose 2 also holds 30, whose nearest
    # neighbour in pose 1 is 11 (d 19 <= tau) while 11's nearest in pose 2 is 12: one-way 30 -> 11
    m, c = run([[10], [11], [12, 30]], tau=20, eps=1)
    assert [3, 1] in m.one_way.tolist()
    assert (c.class_id == -1).all()  # the whole chain 10-11-12 is ambiguous, and so is {30}


def test_features_of_several_images_of_one_pose_form_its_panorama():
    poses = pa.table({"image": ["a0", "a1", "b0"], "pose": pa.array([7, 7, 9], pa.int32()),
                      "grid_i": pa.array([0, 0, 1], pa.int32()), "grid_j": pa.array([0, 0, 0], pa.int32()),
                      "x": [0.0, 0.0, 0.25], "y": [0.0, 0.0, 0.0], "yaw_deg": [0.0, 90.0, 0.0]})
    pose_ids, adj = pose_graph(poses, 4)
    assert pose_ids.tolist() == [7, 9] and adj.toarray().tolist() == [[False, True], [True, False]]
    # the same-looking feature in both images of pose 7 and once in pose 9
    fp = feature_poses(np.array(["a0", "a1", "b0"], dtype=object), poses, "features")
    assert fp.tolist() == [0, 0, 1]
    desc = np.array([[50], [50], [51]], np.uint8)
    m = eq.match_class_pairs(desc, fp, 2, pairs_within(adj, 1), tau=10)
    c = eq.equivalence_classes(fp, m)
    # 51's nearest neighbour in pose 7 is the first 50 (tie -> smallest index), so the second 50
    # -> 51 is one-way: the look-alikes of one pose are excluded
    assert m.mutual.tolist() == [[0, 2]] and m.one_way.tolist() == [[1, 2]]
    assert (c.class_id == -1).all()
    with pytest.raises(InputError, match="not in poses.csv"):
        feature_poses(np.array(["zz"], dtype=object), poses, "features")


# --- oracles --------------------------------------------------------------------------------

def nearest(desc: np.ndarray, f: int, candidates: np.ndarray) -> tuple[int, float]:
    d = np.linalg.norm(desc[candidates].astype(float) - desc[f].astype(float), axis=1)
    k = int(np.argmin(d))  # first minimum: candidates are in increasing index order
    return int(candidates[k]), float(d[k])


def thesis_algorithm(desc, pose, n_poses, dist, tau, eps, pair_order):
    """Algorithm 6.3 (SPEC §3.8) line by line, with scipy's union-find; returns (class of each
    feature as a frozenset of members, excluded flag of each feature)."""
    members = [np.flatnonzero(pose == v) for v in range(n_poses)]
    sets = DisjointSet()
    excluded_roots: set = set()  # the excluded flag lives on the current root of a class

    def new_class(f):
        sets.add(f)

    def exclude(f):
        excluded_roots.add(sets[f])

    def merge(f, g):
        flag = sets[f] in excluded_roots or sets[g] in excluded_roots
        excluded_roots.discard(sets[f])
        excluded_roots.discard(sets[g])
        sets.merge(f, g)
        if flag:
            excluded_roots.add(sets[f])

    for v, w in pair_order:
        for f in members[v]:
            if f not in sets:
                new_class(f)
            if len(members[w]) == 0:
                continue
            f2, d = nearest(desc, f, members[w])
            if d <= tau:
                back, _ = nearest(desc, f2, members[v])
                if back == f:
                    if f2 not in sets:
                        new_class(f2)
                        merge(f, f2)
                    elif not sets.connected(f, f2):
                        merge(f, f2)
                else:
                    exclude(f)
                    if f2 not in sets:
                        new_class(f2)
                    exclude(f2)
    for f in range(len(desc)):  # features never compared (no pose within eps) are singletons
        if f not in sets:
            new_class(f)
    for v in range(n_poses):
        roots = [sets[f] for f in members[v]]
        for r in {r for r in roots if roots.count(r) > 1}:
            excluded_roots.add(r)
    cls = [frozenset(sets.subset(f)) for f in range(len(desc))]
    excl = np.array([sets[f] in excluded_roots for f in range(len(desc))])
    return cls, excl


def graph_oracle(desc, pose, dist, tau, eps):
    """The order-independent formulation of SPEC §3.8 with networkx components."""
    n = len(desc)
    g = nx.Graph()
    g.add_nodes_from(range(n))
    one_way_members = set()
    for f in range(n):
        for w in np.unique(pose):
            if w == pose[f] or not (1 <= dist[pose[f], w] <= eps):
                continue
            f2, d = nearest(desc, f, np.flatnonzero(pose == w))
            if d > tau:
                continue
            back, _ = nearest(desc, f2, np.flatnonzero(pose == pose[f]))
            if back == f:
                g.add_edge(f, f2)
            else:
                one_way_members |= {f, f2}
    cls, excl = [None] * n, np.zeros(n, bool)
    for comp in nx.connected_components(g):
        fs = frozenset(comp)
        bad = bool(fs & one_way_members) or len({pose[f] for f in fs}) < len(fs)
        for f in fs:
            cls[f], excl[f] = fs, bad
    return cls, excl


@st.composite
def worlds(draw):
    nx_, ny_ = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    n_poses = nx_ * ny_
    counts = draw(st.lists(st.integers(0, 4), min_size=n_poses, max_size=n_poses))
    dim = draw(st.integers(1, 3))
    desc = np.array(draw(st.lists(st.lists(st.integers(0, 6), min_size=dim, max_size=dim),
                                  min_size=sum(counts), max_size=sum(counts))), np.uint8)
    desc = desc.reshape(sum(counts), dim)
    pose = np.repeat(np.arange(n_poses), counts)
    perm = np.array(draw(st.permutations(range(len(pose)))), dtype=np.int64)
    tau = draw(st.sampled_from([0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 9.0]))
    eps = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**16))
    gi, gj = np.divmod(np.arange(n_poses), ny_)
    return desc[perm], pose[perm], n_poses, grid_adjacency(gi, gj), tau, eps, seed


@st.composite
def drifting_worlds(draw):
    """1-D descriptors drifting by a fixed step from pose to pose along a path: long chains of
    mutual matches that may wrap onto another feature of the first pose."""
    n_poses, k = draw(st.integers(2, 5)), draw(st.integers(1, 3))
    drift = draw(st.integers(2, 5))
    spacing = drift * draw(st.integers(1, 4)) + draw(st.integers(0, 2))
    vals, pose = [], []
    for p in range(n_poses):
        for f in range(k):
            if draw(st.integers(0, 3)):  # drop a quarter of the features
                vals.append(f * spacing + p * drift + draw(st.integers(0, 1)))
                pose.append(p)
    tau = draw(st.sampled_from([3.0, 5.0, 7.0]))
    eps, seed = draw(st.integers(1, 3)), draw(st.integers(0, 2**16))
    return (np.array(vals, np.uint8).reshape(-1, 1), np.array(pose, np.int64), n_poses,
            path_graph(n_poses), tau, eps, seed)


@settings(max_examples=80, deadline=None)
@given(st.one_of(worlds(), drifting_worlds()))
def test_classes_agree_with_algorithm_6_3_and_the_order_independent_oracle(world):
    desc, pose, n_poses, adj, tau, eps, seed = world
    dist = graph_distances(adj)
    pairs = pairs_within(adj, eps)
    matches = eq.match_class_pairs(desc, pose, n_poses, pairs, tau)
    c = eq.equivalence_classes(pose, matches)
    n = len(desc)

    ordered = [(v, w) for v, w in itertools.permutations(range(n_poses), 2) if 1 <= dist[v, w] <= eps]
    np.random.default_rng(seed).shuffle(ordered)
    thesis_cls, thesis_excl = thesis_algorithm(desc, pose, n_poses, dist, tau, eps, ordered)
    graph_cls, graph_excl = graph_oracle(desc, pose, dist, tau, eps)

    ours = [frozenset(np.flatnonzero(c.component == c.component[f]).tolist()) for f in range(n)]
    assert ours == thesis_cls == graph_cls
    assert ((c.class_id < 0) == thesis_excl).all() and (thesis_excl == graph_excl).all()
    # the relation on retained features is an equivalence with one feature per pose per class
    kept = np.flatnonzero(c.class_id >= 0)
    for f, g in itertools.product(kept, kept):
        same = c.class_id[f] == c.class_id[g]
        assert same == (c.class_id[g] == c.class_id[f])
        if same and f != g:
            assert pose[f] != pose[g]
    # retained class ids are 0..n-1 in the order of their first member; reasons explain exclusions
    first = np.unique(c.class_id[kept], return_index=True)[1]
    assert np.array_equal(c.class_id[kept][np.sort(first)], np.arange(c.n_classes))
    assert ((c.reason != 0) == (c.class_id < 0)).all()


@settings(max_examples=40, deadline=None)
@given(worlds(), st.sampled_from([0.5, 1.0, 2.0, 4.0]))
def test_matches_within_a_smaller_tau_equal_a_run_with_it(world, small):
    desc, pose, n_poses, adj, tau, eps, _ = world
    pairs = pairs_within(adj, eps)
    big = eq.match_class_pairs(desc, pose, n_poses, pairs, 9.0).within(small)
    direct = eq.match_class_pairs(desc, pose, n_poses, pairs, small)
    for a, b in ((big.mutual, direct.mutual), (big.one_way, direct.one_way),
                 (big.mutual_sqdist, direct.mutual_sqdist)):
        assert np.array_equal(a, b)


def test_match_pose_pair_is_exact_on_sift_sized_descriptors():
    rng = np.random.default_rng(5)
    a = rng.integers(0, 256, (700, 128))
    noisy = lambda rows: np.clip(rows + rng.integers(-30, 31, rows.shape), 0, 255)  # noqa: E731
    # noisy copies of 600 rows, a second copy of 50 of them (one of each two is one-way), noise
    b = np.r_[noisy(a[:600]), noisy(a[:50]), rng.integers(0, 256, (250, 128))]
    tau = 400.0
    mutual, ab, ba, d2 = eq.match_pose_pair(a.astype(np.float32), b.astype(np.float32), tau)
    sq = (a ** 2).sum(1)[:, None] + (b ** 2).sum(1)[None, :] - 2 * a @ b.T  # exact int64
    nn_ab, nn_ba = sq.argmin(1), sq.argmin(0)
    tau2 = tau ** 2
    want_mutual = [(i, nn_ab[i]) for i in range(len(a)) if sq[i, nn_ab[i]] <= tau2 and nn_ba[nn_ab[i]] == i]
    want_ab = [(i, nn_ab[i]) for i in range(len(a)) if sq[i, nn_ab[i]] <= tau2 and nn_ba[nn_ab[i]] != i]
    want_ba = [(j, nn_ba[j]) for j in range(len(b)) if sq[nn_ba[j], j] <= tau2 and nn_ab[nn_ba[j]] != j]
    assert len(want_mutual) > 500 and len(want_ba) >= 40
    assert [tuple(r) for r in mutual.tolist()] == want_mutual
    assert [tuple(r) for r in ab.tolist()] == want_ab
    assert [tuple(r) for r in ba.tolist()] == want_ba
    exact = [sq[i, j] for i, j in want_mutual + want_ab] + [sq[i, j] for j, i in want_ba]
    assert np.array_equal(d2, np.array(exact, dtype=np.float64))


# --- helpers and tables ---------------------------------------------------------------------

def test_pairs_within_matches_graph_distances():
    gi, gj = np.divmod(np.arange(20), 4)
    adj = grid_adjacency(gi, gj)
    dist = graph_distances(adj)
    for eps in (1, 2, 5):
        want = np.argwhere(np.triu((dist >= 1) & (dist <= eps)))
        assert np.array_equal(pairs_within(adj, eps, chunk=3), want)


def test_split_pairs_covers_every_pair_once_with_balanced_cost():
    rng = np.random.default_rng(0)
    cost = rng.uniform(1, 10, 1000)
    blocks = eq.split_pairs(np.zeros((1000, 2)), cost, 7)
    assert np.array_equal(np.concatenate(blocks), np.arange(1000))
    sums = np.array([cost[b].sum() for b in blocks])
    assert sums.max() - sums.min() <= 2 * cost.max()
    assert [len(b) for b in eq.split_pairs(np.zeros((2, 2)), np.ones(2), 4)].count(0) == 2


def test_tables_round_trip_and_record_reasons():
    _, c = run([[10, 20], [19], [50]], tau=10, eps=1)
    m, _ = run([[10, 20], [19], [50]], tau=10, eps=1)
    back = matches_from_table(matches_table(m))
    assert all(np.array_equal(getattr(back, k), getattr(m, k))
               for k in ("mutual", "one_way", "mutual_sqdist", "one_way_sqdist"))
    feats = pa.table({"image": ["p0a", "p0b", "p1", "p2"], "keypoint": pa.array([0, 1, 0, 0], pa.int32())})
    t = classes_table(feats, np.array([10, 11, 12]), np.array([0, 0, 1, 2]), c)
    assert t.column("pose").to_pylist() == [10, 10, 11, 12]
    assert t.column("class").to_pylist() == [None, None, None, 0]
    assert t.column("excluded").to_pylist() == ["asymmetric_match"] * 3 + [None]


def test_descriptor_matrix_checks_the_column_type():
    values = np.arange(256, dtype=np.uint8)
    ok = pa.table({"descriptor": pa.FixedSizeListArray.from_arrays(pa.array(values), 128)})
    assert descriptor_matrix(ok, "f").tolist() == values.reshape(2, 128).tolist()
    for bad in (pa.array(values.astype(float)), pa.array(values[:6])):
        table = pa.table({"descriptor": pa.FixedSizeListArray.from_arrays(bad, 128 if len(bad) > 6 else 3)})
        with pytest.raises(InputError, match=r"fixed_size_list<uint8>\[128\]"):
            descriptor_matrix(table, "f")


def test_summary_counts():
    _, c = run([[10, 20, 90], [19, 91], [92]], tau=10, eps=1)
    pose = np.array([0, 0, 0, 1, 1, 2])
    s = eq.classes_summary(c, pose, 3)
    assert s["image_features"] == 6 and s["classes_retained"] == 1
    assert s["classes_excluded"]["asymmetric_match"] == 2  # {10} and {20, 19}
    assert s["poses_per_class_histogram"]["3-4"] == 1  # {90, 91, 92}
    assert s["mean_classes_per_pose"] == pytest.approx(1.0)


def test_unique_pairs_equals_numpy_unique_rows():
    rng = np.random.default_rng(2)
    a, b = rng.integers(0, 50, 2000), rng.integers(0, 7, 2000)
    rows, counts = np.unique(np.c_[a, b], axis=0, return_counts=True)
    ua, ub, uc = eq.unique_pairs(a, b)
    assert np.array_equal(np.c_[ua, ub], rows) and np.array_equal(uc, counts)
    assert [len(x) for x in eq.unique_pairs(np.zeros(0, int), np.zeros(0, int))] == [0, 0, 0]
