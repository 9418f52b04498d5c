"""View-level regions: the view graph, the view world and its decomposition, and their databases."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
import scipy.sparse as sp

from landmarkdb.dataset import POSES_CSV_SCHEMA, unique_poses
from landmarkdb.decomposition import check_decomposition, decompose
from landmarkdb.errors import InputError
from landmarkdb.features import DESCRIPTOR_SIZE, features_table
from landmarkdb.landmarks import build, observations
from landmarkdb.pose_graph import grid_adjacency
from landmarkdb.poses.tables import poses_table as fitted_table
from landmarkdb.regions import (VIEW_REGIONS_SCHEMA, RegionParams, dataset_views, decompose_views_dataset,
                                heading_keys, regions_summary, view_adjacency, view_regions_table,
                                view_visibility, visibility_world)

HEADINGS = (0.0, 90.0, 180.0, 270.0)
SOURCES = {"poses": "poses.csv", "classes": "classes.parquet", "visibility": "visibility_filtered.parquet"}


def poses_csv(nx: int, ny: int, headings=HEADINGS, missing=()) -> pa.Table:
    """poses.csv of an nx x ny grid (pose id 10 * row + 7), one image per heading except the
    (pose, heading) pairs in ``missing``."""
    rows = []
    for p in range(nx * ny):
        i, j = divmod(p, ny)
        rows += [(f"p{p}_h{int(h)}.png", 10 * p + 7, i, j, 0.25 * i, 0.25 * j, h)
                 for h in headings if (p, h) not in missing]
    return pa.table(dict(zip(POSES_CSV_SCHEMA.names, map(list, zip(*rows)))), schema=POSES_CSV_SCHEMA)


def members(seen: dict[str, list[int]]) -> pa.Table:
    """classes.parquet rows (image, class) of the images' members, plus one non-member."""
    image = [name for name, cs in seen.items() for _ in cs] + ["p0_h0.png"]
    cls = [c for cs in seen.values() for c in cs] + [None]
    return pa.table({"image": image, "class": pa.array(cls, pa.int32())})


def kept(table: pa.Table, m: pa.Table) -> pa.Table:
    """visibility_filtered.parquet keeping every (pose, class) that some image of the pose sees."""
    pose_of = dict(zip(table.column("image").to_pylist(), table.column("pose").to_pylist()))
    pairs = sorted({(pose_of[i], c) for i, c in zip(m.column("image").to_pylist(), m.column("class").to_pylist())
                    if c is not None})
    return pa.table({"pose": pa.array([p for p, _ in pairs], pa.int32()),
                     "class": pa.array([c for _, c in pairs], pa.int32())})


def params(delta: int = 0) -> RegionParams:
    return RegionParams(delta=delta, holes="bounded", seed=0, phi=0.85, connectivity=4, graph=None, improve=None)


def test_view_graph_is_the_cartesian_product_of_grid_and_heading_cycle():
    table = poses_csv(2, 3)
    u = unique_poses(table)
    views = dataset_views(table, u["pose"], "poses.csv")
    grid = grid_adjacency(u["grid_i"], u["grid_j"], 4)
    adj = view_adjacency(grid, views.pose, views.heading)
    cycle = sp.csr_array(np.roll(np.eye(4, dtype=int), 1, axis=1) + np.roll(np.eye(4, dtype=int), -1, axis=1))
    product = sp.kron(grid.astype(int), sp.eye(4, dtype=int)) + sp.kron(sp.eye(6, dtype=int), cycle)
    assert adj.nnz // 2 == 7 * 4 + 6 * 4  # |E(G)| h + n |E(C_h)|
    assert (adj != (product > 0)).nnz == 0  # views sorted by (pose, heading): row 4 p + h
    assert (adj != adj.T).nnz == 0 and adj.diagonal().sum() == 0


def test_missing_heading_drops_its_edges_and_closes_the_cycle_over_the_gap():
    table = poses_csv(2, 3, missing={(0, 180.0)})  # pose 0: a corner with 2 grid neighbours
    u = unique_poses(table)
    views = dataset_views(table, u["pose"], "poses.csv")
    adj = view_adjacency(grid_adjacency(u["grid_i"], u["grid_j"], 4), views.pose, views.heading)
    assert len(views) == 23
    assert adj.nnz // 2 == (7 * 4 - 2) + (5 * 4 + 3)  # 2 moves at heading 180 and 1 turn fewer
    at = {(int(p), float(h)): v for v, (p, h) in enumerate(zip(views.pose, views.heading))}
    assert adj[at[0, 90.0], at[0, 270.0]]  # the turn 90 -> 270 skips the missing heading
    assert adj[at[0, 270.0], at[0, 0.0]] and adj[at[0, 0.0], at[0, 90.0]]
    assert adj[at[0, 90.0]].sum() == 2 + 2  # two turns, two moves (poses 1 and 3)
    assert adj[at[1, 180.0]].sum() == 2 + 2  # pose 1 (an edge pose): poses 2 and 4, not pose 0
    assert not adj[at[1, 180.0], at[1, 0.0]]  # no turn across a heading


def test_two_and_one_headings_and_heading_keys():
    assert heading_keys(np.array([-90.0, 270.0000000001, 359.99999999, -0.0, 450.0])).tolist() == [
        270.0, 270.0, 0.0, 0.0, 90.0]
    table = poses_csv(1, 2, headings=(0.0, 180.0), missing={(1, 180.0)})
    u = unique_poses(table)
    views = dataset_views(table, u["pose"], "poses.csv")
    adj = view_adjacency(grid_adjacency(u["grid_i"], u["grid_j"], 4), views.pose, views.heading)
    assert adj.nnz // 2 == 2  # pose 0 turns 0 <-> 180 (one edge), the move at heading 0


def test_two_images_at_one_heading_name_the_line():
    table = poses_csv(1, 2)
    rows = table.to_pylist()
    rows[1]["yaw_deg"] = -360.0  # pose 7 at 0 degrees twice: lines 2 and 3
    table = pa.Table.from_pylist(rows, schema=POSES_CSV_SCHEMA)
    with pytest.raises(InputError, match=r"poses.csv: line 3: pose 7 has a second image at yaw_deg 0 "
                                         r"\(first on line 2\)"):
        dataset_views(table, unique_poses(table)["pose"], "poses.csv")


def test_unknown_image_in_classes_is_an_input_error():
    table = poses_csv(1, 2)
    m = members({"p0_h0.png": [1], "elsewhere.png": [1]})
    with pytest.raises(InputError, match="classes.parquet: column 'image' holds images that are not in poses.csv"):
        view_visibility(table, unique_poses(table)["pose"], m, kept(table, members({"p0_h0.png": [1]})), SOURCES)


def test_views_see_only_what_the_filter_kept_at_their_pose():
    table = poses_csv(1, 2)
    m = members({"p0_h0.png": [3, 5], "p1_h0.png": [3, 5]})
    filtered = pa.table({"pose": pa.array([7, 7, 17], pa.int32()), "class": pa.array([3, 5, 5], pa.int32())})
    views, view_index, class_id = view_visibility(table, unique_poses(table)["pose"], m, filtered, SOURCES)
    seen = sorted((views.image[v], int(c)) for v, c in zip(view_index, class_id))
    assert seen == [("p0_h0.png", 3), ("p0_h0.png", 5), ("p1_h0.png", 5)]  # (17, 3) was filtered away


def chain_world():
    """A 1 x 4 chain: heading 0 sees A = 1 everywhere and A2 = 2 at poses 0, 1; heading 180 sees
    B = 3 everywhere. Poses 2, 3 see k = 2 features, {A, B}, only in two different images."""
    table = poses_csv(1, 4)
    seen = {f"p{p}_h0.png": [1] + ([2] if p < 2 else []) for p in range(4)}
    seen.update({f"p{p}_h180.png": [3] for p in range(4)})
    return table, members(seen)


def test_view_regions_exist_where_pose_regions_need_two_images():
    table, m = chain_world()
    u = unique_poses(table)
    views, view_index, class_id = view_visibility(table, u["pose"], m, kept(table, m), SOURCES)
    world, classes, dec = decompose_views_dataset(u, views, view_index, class_id, "B.2", 2, 0, params())
    assert [views.image[r].tolist() for r in dec.regions] == [["p0_h0.png", "p1_h0.png"]]
    assert [classes[f].tolist() for f in dec.features] == [[1, 2]]
    assert check_decomposition(world, dec, 2, 0, 0) == []

    # the pose level covers poses 2, 3 with {A, B}: no single image of them sees both
    pose_vis = kept(table, m)
    pose_world, pose_classes = visibility_world(grid_adjacency(u["grid_i"], u["grid_j"], 4),
                                                np.c_[u["x"], u["y"]],
                                                np.searchsorted(u["pose"], pose_vis.column("pose")),
                                                np.asarray(pose_vis.column("class")))
    pose_dec = decompose(pose_world, "B.2", 2)
    assert check_decomposition(pose_world, pose_dec, 2, 0, 0) == []
    image_sees = {}
    for name, c in zip(m.column("image").to_pylist(), m.column("class").to_pylist()):
        image_sees.setdefault(name, set()).add(c)
    for region, feats in zip(pose_dec.regions, pose_dec.features):
        want = set(pose_classes[feats].tolist())
        in_one_image = [n for n, s in image_sees.items() if int(n[1]) in region and want <= s]
        if {2, 3} & set(region.tolist()):
            assert want == {1, 3} and not in_one_image


def random_dataset(seed: int, nx: int = 4, ny: int = 3):
    """A grid whose views see overlapping runs of 8 classes by heading (each of three consecutive
    headings sees 2 classes in common, so that eps 1 balls can be covered), each class kept in
    a view with probability 0.85."""
    rng = np.random.default_rng(seed)
    table = poses_csv(nx, ny, missing={(5, 90.0)})
    seen = {}
    for name, h in zip(table.column("image").to_pylist(), table.column("yaw_deg").to_pylist()):
        run = (int(h) // 90 * 2 + np.arange(6)) % 8
        seen[name] = sorted(run[rng.random(6) < 0.85].tolist())
    return table, members(seen)


@pytest.mark.parametrize("algorithm", ["B.2", "SC+LS", "A.1"])
@pytest.mark.parametrize("eps", [0, 1])
def test_view_decomposition_passes_the_check_and_is_deterministic(algorithm, eps):
    table, m = random_dataset(3)
    u = unique_poses(table)
    views, view_index, class_id = view_visibility(table, u["pose"], m, kept(table, m), SOURCES)
    world, classes, dec = decompose_views_dataset(u, views, view_index, class_id, algorithm, 2, eps, params(2))
    assert len(dec) > 0
    assert check_decomposition(world, dec, 2, eps, 2) == []
    out = view_regions_table(dec, views, u["pose"], classes)
    assert out.schema.equals(VIEW_REGIONS_SCHEMA)
    # every row's image sees every feature of its region
    sees = {(views.image[v], int(c)) for v, c in zip(view_index, class_id)}
    assert all((i, f) in sees for i, fs in zip(out.column("image").to_pylist(), out.column("features").to_pylist())
               for f in fs)
    # same table again, and from poses.csv rows in another order
    shuffled = table.take(np.random.default_rng(1).permutation(table.num_rows))
    v2, i2, c2 = view_visibility(shuffled, u["pose"], m, kept(table, m), SOURCES)
    again = view_regions_table(decompose_views_dataset(u, v2, i2, c2, algorithm, 2, eps, params(2))[2], v2,
                               u["pose"], classes)
    assert again.equals(out)
    keys = list(zip(out.column("region").to_pylist(), out.column("pose").to_pylist(),
                    heading_keys(np.array([int(n.split("_h")[1][:-4]) for n in out.column("image").to_pylist()]))))
    assert keys == sorted(keys)
    entry = regions_summary(world, dec, algorithm, 2, eps, 2, nodes="views")
    assert entry["nodes"] == "views" and entry["regions"] == len(dec) and 0 < entry["coverage"] <= 1


def test_landmark_database_of_a_view_setting_takes_the_region_images():
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (2, DESCRIPTOR_SIZE), dtype=np.uint8)
    # poses 0..2 at x = 0, 1, 2, each with images at 0 and 180 degrees that both see classes 0, 1
    images = [f"p{p}_h{h}.png" for p in range(3) for h in (0, 180)]
    features = pa.concat_tables([features_table(n, np.c_[np.array([[5.0, 6.0], [7.0, 8.0]]), np.ones((2, 3)),
                                                         np.zeros(2)], base) for n in images])
    classes = pa.table({"image": [n for n in images for _ in range(2)],
                        "keypoint": pa.array([0, 1] * 6, pa.int32()),
                        "pose": pa.array([int(n[1]) for n in images for _ in range(2)], pa.int32()),
                        "class": pa.array([0, 1] * 6, pa.int32())})
    region = ["p0_h180.png", "p1_h180.png"]  # a view region at heading 180 only
    regions = pa.table({"region": pa.array([0, 0], pa.int32()), "pose": pa.array([0, 1], pa.int32()),
                        "image": region, "features": pa.array([[0, 1]] * 2, pa.list_(pa.int32()))},
                       schema=VIEW_REGIONS_SCHEMA)
    fitted = fitted_table("ours", images, np.full((6, 4), 0.5), np.full((6, 3), 0.5), np.ones(6, dtype=bool))
    db = build(regions, observations(classes, features), {p: (float(p), 0.0) for p in range(3)}, fitted)
    assert sorted(set(db.column("image").to_pylist())) == region
    by_pose = build(regions.drop(["image"]), observations(classes, features), {p: (float(p), 0.0) for p in range(3)},
                    fitted)
    assert sorted(set(by_pose.column("image").to_pylist())) == ["p0_h0.png", "p1_h0.png"]  # first of each pose


def test_report_lists_view_settings_apart_from_the_pose_settings():
    from dataclasses import replace

    from landmarkdb.report import sections
    from landmarkdb.report.data import is_view_setting, parse_setting, stage_times
    from report_data import synthetic_data

    assert parse_setting("SC+LS_k6_e1_views") == ("SC+LS", 6, 1) and is_view_setting("B.2_k4_e0_views")
    assert not is_view_setting("B.2_k4_e0")
    data = synthetic_data(settings=((2, 0),))
    view_entry = dict(data.metrics["decomposition"][0], nodes="views", regions=7, mean_region_poses=12.5)
    landmarks = {**data.metrics["landmarks"], "B.2_k2_e0_views": data.metrics["landmarks"]["B.2_k2_e0"]}
    data = replace(data, metrics={**data.metrics, "decomposition": [*data.metrics["decomposition"], view_entry],
                                  "landmarks": landmarks},
                   benchmarks={"regions/B.2_k2_e0.tsv": 1.0, "regions/B.2_k2_e0_views.tsv": 2.0})
    body = sections.regions_section(data)[0].body
    pose_part, view_part = body.split("View-level settings", 1)
    assert "<td>B.2_k2_e0</td>" in pose_part and "B.2_k2_e0_views" not in pose_part
    assert "<td>B.2_k2_e0_views</td>" in view_part and "mean views per region" in view_part
    assert "B.2_k2_e0_views" in sections.landmarks_section(data)[0].body
    assert {(g.stage, g.job) for g in stage_times(data.benchmarks)} == {("regions", "decompose"),
                                                                      ("regions", "decompose views")}


def test_a_capture_of_one_image_per_pose_has_its_pose_graph_as_view_graph():
    from landmarkdb.regions import view_adjacency
    chain = sp.csr_array(sp.diags([np.ones(4), np.ones(4)], [-1, 1], shape=(5, 5)).astype(bool))
    headings = np.array([0.4, 359.1, 2.7, 1.0, 0.0])  # a car's frames: every heading its own
    adj = view_adjacency(chain, np.arange(5), headings)
    assert (adj.toarray() == chain.toarray()).all()
    # poses of several views keep the rule: a translation only at one heading
    two = view_adjacency(sp.csr_array(np.array([[0, 1], [1, 0]], bool)), np.array([0, 0, 1, 1]),
                         np.array([0.0, 90.0, 0.0, 45.0]))
    assert two.toarray()[0, 2] and not two.toarray()[1, 3] and not two.toarray()[0, 3]
