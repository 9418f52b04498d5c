"""The 2-D world simulator: visibility rules, determinism, calibration, plots and the table round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import yaml
from matplotlib.figure import Figure

from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.errors import InputError
from landmarkdb.pose_graph import grid_adjacency
from landmarkdb.simulator import (build_world, generate_world, parse_setting, plot_world,
                                  settings_from_config, world_from_table, world_rng, world_to_table)
from landmarkdb.simulator.distributions import parse_mixture
from landmarkdb.world import Decomposition

CONFIG = Path(__file__).resolve().parents[1] / "config.yaml"
SQUARE = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])  # CCW; edge 3 is the wall x = 0


def _pose(world, x: float, y: float) -> int:
    """Index of the pose at (x, y)."""
    d = np.linalg.norm(world.positions - [x, y], axis=1)
    assert d.min() < 1e-9, f"no pose at ({x}, {y})"
    return int(d.argmin())


def _sees(world, x: float, y: float, f: int = 0) -> bool:
    return bool(world.visibility[[_pose(world, x, y)], [f]][0])


def _one_feature(perimeter, obstacles=(), edge=3, t=0.5, extent=60.0, rng=(1.0, 8.0)):
    """A world with a single feature; poses at (i + 1/2) * 1 m."""
    return build_world(perimeter, list(obstacles), [edge], [t], [extent], [rng], spacing_m=1.0)


# --- visibility rules on hand-made worlds --------------------------------------------------------

def test_feature_in_wedge_and_range_is_visible_and_faces_free_space():
    world, geo = _one_feature(SQUARE)  # feature at (0, 5) on the wall x = 0, axis +x
    np.testing.assert_allclose(geo.feature_xy[0], [0.0, 5.0])
    np.testing.assert_allclose(geo.feature_axis[0], [1.0, 0.0])
    assert _sees(world, 4.5, 5.5)
    assert _sees(world, 7.5, 5.5)


def test_outside_the_wedge_is_not_visible():
    world, _ = _one_feature(SQUARE, extent=60.0)  # half-angle 30 deg
    assert _sees(world, 4.5, 6.5)        # 18 deg off the axis
    assert not _sees(world, 2.5, 7.5)    # 45 deg off the axis, 3.5 m away
    assert not _sees(world, 0.5, 5.5)    # 45 deg, 0.7 m away


def test_full_opening_reading_of_the_extent():
    """extent is the full opening: a pose 20 deg off the axis is seen with 45 deg, not with 35 deg."""
    y = 5.5 + 4.5 * np.tan(np.radians(20.0))  # feature height on the wall x = 0 (edge 3 runs down)
    for extent, seen in ((45.0, True), (35.0, False)):
        world, geo = build_world(SQUARE, [], [3], [(10.0 - y) / 10.0], [extent], [[0.5, 9.0]], spacing_m=1.0)
        np.testing.assert_allclose(geo.feature_xy[0], [0.0, y])
        assert _sees(world, 4.5, 5.5) is seen


def test_range_limits():
    world, _ = _one_feature(SQUARE, extent=90.0, rng=(2.0, 6.0))
    assert not _sees(world, 1.5, 5.5)    # 1.6 m: nearer than d_min
    assert _sees(world, 3.5, 5.5)
    assert _sees(world, 5.5, 5.5)        # 5.52 m
    assert not _sees(world, 6.5, 5.5)    # 6.5 m: beyond d_max


def test_feature_behind_an_obstacle_is_not_visible():
    block = np.array([[3.0, 4.0], [4.0, 4.0], [4.0, 7.0], [3.0, 7.0]])
    world, geo = _one_feature(SQUARE, obstacles=[block], extent=90.0, rng=(0.5, 9.0))
    assert not _sees(world, 6.5, 5.5)    # the segment to (0, 5) crosses the block
    assert _sees(world, 6.5, 1.5)        # around it
    assert _sees(world, 2.5, 5.5)        # in front of it
    assert not any(np.array_equal(p, [3.5, 5.5]) for p in world.positions)  # no pose inside


def test_features_on_obstacles_face_outwards():
    block = np.array([[3.0, 4.0], [4.0, 4.0], [4.0, 7.0], [3.0, 7.0]])  # edge 5 (4,4)-(4,7) faces +x
    world, geo = build_world(SQUARE, [block], [5], [0.5], [90.0], [[0.1, 9.0]], spacing_m=1.0)
    np.testing.assert_allclose(geo.feature_axis[0], [1.0, 0.0])
    assert _sees(world, 6.5, 5.5)
    assert not _sees(world, 1.5, 5.5)    # behind the block


def test_segment_leaving_a_non_convex_perimeter_is_not_visible():
    ell = np.array([[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10]], dtype=float)  # L-shaped, CCW
    # feature on the bottom wall at (8, 0), axis +y, wide wedge, long range
    world, _ = build_world(ell, [], [0], [0.8], [170.0], [[0.1, 20.0]], spacing_m=1.0)
    assert _sees(world, 7.5, 3.5)
    assert _sees(world, 2.5, 3.5)        # across the inside of the L
    assert not _sees(world, 2.5, 8.5)    # the segment leaves through the reflex corner (4, 4)
    assert _sees(world, 2.5, 4.5)        # the segment stays inside, passing below (4, 4)


def test_a_wall_corner_between_grid_neighbours_blocks_the_move():
    spike = np.array([[4.8, 3.0], [5.2, 3.0], [5.0, 5.8]])  # thin triangle, tip between y=5.5 poses
    world, geo = build_world(SQUARE, [spike], [0], [0.5], [60.0], [[0.5, 9.0]], spacing_m=1.0)
    a, b = _pose(world, 4.5, 5.5), _pose(world, 5.5, 5.5)
    assert not world.adjacency[[a], [b]][0]
    assert world.adjacency[[a], [_pose(world, 4.5, 6.5)]][0]
    assert (world.adjacency != world.adjacency.T).nnz == 0


# --- generated worlds ------------------------------------------------------------------------------

def _small_setting(**features):
    star = {"sides": [{"p": 1.0, "normal": [6, 1]}], "radius_m": [{"p": 1.0, "normal": [7.0, 1.0]}],
            "angle_jitter": 0.5}
    spec = {
        "setting": 9, "target_features_per_pose": 10,
        "perimeter": {"star": star},
        "obstacles": {"count": [{"p": 1.0, "uniform": [3, 3]}],
                      "shape": {"star": {"sides": [{"p": 1.0, "uniform": [3, 6]}],
                                         "radius_m": [{"p": 1.0, "normal": [1.0, 0.3]}], "angle_jitter": 0.8}},
                      "clearance_m": 0.8, "attempts": 200},
        "features": {"per_metre": 2.0, "extent_deg": [{"p": 1.0, "normal": [60.0, 10.0]}],
                     "range_min_m": [{"p": 1.0, "normal": [0.65, 0.2]}],
                     "range_max_m": [{"p": 1.0, "normal": [6.0, 1.0]}], **features},
    }
    return parse_setting("small", spec, spacing_m=0.5, connectivity=4)


def _crosses(a, b, segs):
    """(n, m) closed-segment intersection of segments a[i]-b[i] with segs[j] (plain numpy oracle)."""
    c, d = segs[None, :, :2], segs[None, :, 2:]
    a, b = a[:, None, :], b[:, None, :]

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    return (orient(a, b, c) * orient(a, b, d) <= 0) & (orient(c, d, a) * orient(c, d, b) <= 0)


def _inside_even_odd(poly, pts):
    """Ray-casting point-in-polygon, independent of the package's matplotlib test."""
    x, y = pts[:, 0:1], pts[:, 1:2]
    x1, y1 = poly[:, 0], poly[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    straddle = (y1 > y) != (y2 > y)
    xcross = x1 + (y - y1) * (x2 - x1) / np.where(y2 == y1, 1.0, y2 - y1)
    return (straddle & (x < xcross)).sum(axis=1) % 2 == 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_visibility_matches_a_brute_force_oracle(seed):
    world, geo = generate_world(_small_setting(), np.random.default_rng(seed))
    p, q = world.positions, geo.feature_xy
    assert world.n_poses > 300 and world.n_features > 50 and len(geo.obstacles) == 3
    off = p[:, None, :] - q[None, :, :]
    dist = np.linalg.norm(off, axis=2)
    along = np.einsum("pfk,fk->pf", off, geo.feature_axis)
    cand = ((dist >= geo.feature_range_m[:, 0]) & (dist <= geo.feature_range_m[:, 1])
            & (along >= dist * np.cos(np.radians(geo.feature_extent_deg) / 2)))
    pi, fi = np.nonzero(cand)
    hit = _crosses(p[pi], q[fi], geo.segments)
    hit[np.arange(len(fi)), geo.feature_edge[fi]] = False
    expected = np.zeros_like(cand)
    expected[pi[~hit.any(axis=1)], fi[~hit.any(axis=1)]] = True
    assert np.array_equal(world.visibility.toarray(), expected)
    assert expected.sum() > 1000


@pytest.mark.parametrize("seed", [0, 1])
def test_poses_lie_in_free_space_and_moves_cross_no_wall(seed):
    world, geo = generate_world(_small_setting(), np.random.default_rng(seed))
    p = world.positions
    assert _inside_even_odd(geo.perimeter, p).all()
    for obstacle in geo.obstacles:
        assert not _inside_even_odd(obstacle, p).any()
    np.testing.assert_allclose(p, (geo.grid_ij + 0.5) * geo.spacing_m)
    r, c = world.adjacency.nonzero()
    assert np.abs(geo.grid_ij[r] - geo.grid_ij[c]).sum(axis=1).max() == 1
    assert not _crosses(p[r], p[c], geo.segments).any()
    # obstacles keep their clearance from the perimeter and from each other
    for i, o in enumerate(geo.obstacles):
        assert _inside_even_odd(geo.perimeter, o).all()
        for other in geo.obstacles[i + 1:]:
            assert not _inside_even_odd(other, o).any() and not _inside_even_odd(o, other).any()


def test_same_seed_same_world_other_seed_other_world():
    params = _small_setting()
    w1, g1 = generate_world(params, np.random.default_rng(5))
    w2, g2 = generate_world(params, np.random.default_rng(5))
    w3, _ = generate_world(params, np.random.default_rng(6))
    assert (w1.adjacency != w2.adjacency).nnz == 0 and (w1.visibility != w2.visibility).nnz == 0
    assert np.array_equal(w1.positions, w2.positions) and np.array_equal(g1.feature_xy, g2.feature_xy)
    assert w1.visibility.shape != w3.visibility.shape or (w1.visibility != w3.visibility).nnz > 0
    a = world_rng(7, 1, 3).integers(1 << 30, size=4)
    assert np.array_equal(a, world_rng(7, 1, 3).integers(1 << 30, size=4))
    assert not np.array_equal(a, world_rng(7, 2, 3).integers(1 << 30, size=4))


def test_features_per_pose_scales_with_density():
    """Doubling features.per_metre doubles the mean count (the basis of the calibration)."""
    rng_seeds = range(3)
    means = []
    for per_metre in (2.0, 4.0):
        params = _small_setting(per_metre=per_metre)
        means.append(np.mean([np.diff(generate_world(params, np.random.default_rng(s))[0].visibility.indptr).mean()
                              for s in rng_seeds]))
    assert means[1] / means[0] == pytest.approx(2.0, rel=0.15)


# --- the four calibrated settings of config.yaml -------------------------------------------------

@pytest.fixture(scope="module")
def simulate_config():
    return yaml.safe_load(CONFIG.read_text())["simulate"]


def test_config_settings_are_the_thesis_four(simulate_config):
    settings = settings_from_config(simulate_config)
    assert sorted(p.setting for p in settings.values()) == [1, 2, 3, 4]
    assert {p.setting: p.target_features_per_pose for p in settings.values()} == {1: 30, 2: 95, 3: 41, 4: 117}


@pytest.mark.parametrize("name", ["rect-type1", "rect-type2", "irregular-type1", "irregular-type2"])
def test_calibrated_features_per_pose(simulate_config, name):
    """Mean features visible per pose over 4 pipeline-seeded worlds within 10 % of Table 8.4."""
    params = settings_from_config(simulate_config)[name]
    means = []
    for w in range(4):
        world, geo = generate_world(params, world_rng(simulate_config["seed"], params.setting, w))
        means.append(np.diff(world.visibility.indptr).mean())
        assert geo.dropped_poses < 0.01 * world.n_poses
    assert np.mean(means) == pytest.approx(params.target_features_per_pose, rel=0.10)


# --- config parsing -------------------------------------------------------------------------------

def test_mixture_parsing_and_sampling():
    m = parse_mixture([{"p": 0.1, "uniform": [4, 4]}, {"p": 0.9, "normal": [7, 0.0]}], "sides")
    rng = np.random.default_rng(0)
    counts = [m.sample_count(rng, minimum=3) for _ in range(400)]
    assert set(counts) == {4, 7} and 20 < counts.count(4) < 70
    reals = parse_mixture([{"p": 0.5, "uniform": [0, 1]}, {"p": 0.5, "normal": [10, 1]}], "x").sample(rng, 4000, 0.5)
    assert reals.min() == 0.5 and 0.45 < np.mean(reals > 5) < 0.55
    with pytest.raises(InputError, match=r"sides: component weights sum to 0.5"):
        parse_mixture([{"p": 0.5, "normal": [1, 1]}], "sides")
    with pytest.raises(InputError, match=r"sides\[0\]"):
        parse_mixture([{"p": 1.0, "normal": [1, 1], "uniform": [0, 1]}], "sides")


def test_bad_setting_names_the_key(simulate_config):
    bad = yaml.safe_load(yaml.safe_dump(simulate_config))
    del bad["settings"]["rect-type2"]["features"]["range_max_m"]
    with pytest.raises(InputError, match=r"simulate\.settings\.rect-type2\.features: missing key 'range_max_m'"):
        settings_from_config(bad)
    bad = yaml.safe_load(yaml.safe_dump(simulate_config))
    bad["connectivity"] = 6
    with pytest.raises(InputError, match=r"connectivity"):
        settings_from_config(bad)


# --- Arrow / Parquet round trip and plot --------------------------------------------------------

def test_table_round_trip_is_exact(tmp_path):
    spike = np.array([[4.8, 3.0], [5.2, 3.0], [5.0, 5.8]])
    # features: one on the wall, one nobody sees (range below the nearest pose), trailing
    world, geo = build_world(SQUARE, [spike], [3, 0], [0.5, 0.5], [60.0, 10.0], [[0.5, 9.0], [0.0, 0.1]],
                             spacing_m=1.0)
    assert world.visibility[:, [1]].nnz == 0 and np.diff(world.visibility.indptr).min() == 0
    grid = grid_adjacency(geo.grid_ij[:, 0], geo.grid_ij[:, 1])
    assert world.adjacency.nnz < grid.nnz  # the spike blocks moves, so the links column matters
    path = tmp_path / "world.parquet"
    write_parquet(world_to_table(world, geo), path, stage="simulate", params={"seed": 1})
    back, ij = world_from_table(read_parquet(path), source=str(path))
    assert back.n_features == 2 and back.n_poses == world.n_poses
    assert (back.adjacency != world.adjacency).nnz == 0
    assert (back.visibility != world.visibility).nnz == 0
    assert np.array_equal(back.positions, world.positions) and np.array_equal(ij, geo.grid_ij)


def test_table_round_trip_of_a_generated_world():
    world, geo = generate_world(_small_setting(), np.random.default_rng(3))
    table = world_to_table(world, geo)
    assert table.num_rows >= world.visibility.nnz
    back, ij = world_from_table(pa.Table.from_pylist(table.to_pylist()[::-1], schema=table.schema))
    assert (back.adjacency != world.adjacency).nnz == 0 and (back.visibility != world.visibility).nnz == 0
    assert np.array_equal(back.positions, world.positions) and np.array_equal(ij, geo.grid_ij)


def test_bad_table_is_an_input_error():
    world, geo = _one_feature(SQUARE)
    table = world_to_table(world, geo)
    with pytest.raises(InputError, match="w.parquet: missing column"):
        world_from_table(table.drop_columns(["links"]), source="w.parquet")
    with pytest.raises(InputError, match="metadata"):
        world_from_table(table.replace_schema_metadata({}), source="w.parquet")


def test_plot_world_draws_polygons_features_and_regions():
    world, geo = generate_world(_small_setting(), np.random.default_rng(0))
    half = np.flatnonzero(world.positions[:, 0] < np.median(world.positions[:, 0]))
    rest = np.setdiff1d(np.arange(world.n_poses), half)
    fig = plot_world(world, geo, decomposition=Decomposition([half, rest], [np.arange(4)] * 2),
                     highlight_features=[0, 1])
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert len(ax.patches) == 1 + len(geo.obstacles)
    assert len(ax.images) == 2
    fig.canvas.draw()
