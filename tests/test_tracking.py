"""Tracking filters on synthetic landmark maps: geometry, paths, odometry, sigma-MCL,
EKF, kidnapping, scoring. Fast: a few hundred points, tens of frames."""

from __future__ import annotations

import numpy as np
import pytest

from landmarkdb.camera import Camera
from landmarkdb.render.raycast import project as render_project
from landmarkdb.tracking import (EKFParams, FrameScores, FreeFloor, MCLParams, Observation,
                                 OdometryNoise, PathParams, ProtocolParams, Rig, compose, errors,
                                 kidnap_sequence, noisy_odometry, project, random_path, relative,
                                 summarize, systematic_resample)
from landmarkdb.tracking.protocol import settled_at
from landmarkdb.localize import LandmarkDatabase, Query, make_regions
from landmarkdb.tracking.run import FrameMatches, run_dead_reckoning, run_ekf, run_mcl, run_mcl_switching
from landmarkdb.tracking.switching import SwitchParams

CAMERA = Camera.from_hfov(320, 240, 60.0)
RIG = Rig(CAMERA, 1.0, (0.0, 90.0, 180.0, 270.0))
ROOM = (6.0, 4.0)


def wall_points(rng, n=240):
    """Points on the four walls of a 6 m x 4 m room, 0.2..2.4 m high."""
    pts = rng.uniform([0, 0, 0.2], [*ROOM, 2.4], (n, 3))
    wall = rng.integers(0, 4, n)
    pts[wall == 0, 0], pts[wall == 1, 0] = 0.0, ROOM[0]
    pts[wall == 2, 1], pts[wall == 3, 1] = 0.0, ROOM[1]
    return pts


def observe(pose, points, rng, noise_px=1.0, outliers=0.0):
    """Every visible point at its projected pixel plus noise; a share replaced by random pixels."""
    parts = []
    for c in range(len(RIG.offsets_deg)):
        uv, depth = project(RIG, pose[None], np.full(len(points), c), points)
        uv, depth = uv[0], depth[0]
        idx = np.flatnonzero((depth > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < CAMERA.width)
                             & (uv[:, 1] >= 0) & (uv[:, 1] < CAMERA.height))
        pix = uv[idx] + rng.normal(0, noise_px, (len(idx), 2))
        bad = rng.random(len(idx)) < outliers
        pix[bad] = rng.uniform([0, 0], [CAMERA.width, CAMERA.height], (int(bad.sum()), 2))
        parts.append(Observation(np.full(len(idx), c), pix, points[idx], idx))
    return Observation.concat(parts)


@pytest.fixture(scope="module")
def world():
    rng = np.random.default_rng(0)
    points = wall_points(rng)
    floor = FreeFloor.from_boxes((0.5, 0.5, 5.5, 3.5), [[2.5, 1.6, 3.2, 2.2, 1.0]], 0.3)
    path = random_path(floor, PathParams(frames=80), rng)
    noise = OdometryNoise()
    odometry = noisy_odometry(path, noise, rng)
    data = FrameMatches([observe(p, points, rng, outliers=0.2) for p in path], np.zeros((len(path), 4)))
    return floor, path, noise, odometry, data


def test_projection_matches_the_renderers_camera_convention():
    rng = np.random.default_rng(1)
    points = wall_points(rng, 50)
    pose = np.array([2.0, 1.5, 0.7])
    for cam in range(4):
        R, t = RIG.cam_from_world(pose, cam)
        uv_ref, z_ref = render_project(CAMERA, R, t, points)
        uv, z = project(RIG, pose[None], np.full(len(points), cam), points)
        ahead = z_ref > 0
        np.testing.assert_allclose(uv[0][ahead], uv_ref[ahead], atol=1e-6)
        np.testing.assert_allclose(z[0], z_ref, atol=1e-9)


def test_compose_and_relative_are_inverse():
    rng = np.random.default_rng(2)
    a = rng.uniform(-3, 3, (20, 3))
    b = rng.uniform(-3, 3, (20, 3))
    b[:, 2] = (b[:, 2] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(compose(a, relative(a, b)), b, atol=1e-12)


def test_random_path_is_smooth_and_stays_on_the_free_floor(world):
    floor, path, *_ = world
    params = PathParams(frames=300)
    long_path = random_path(floor, params, np.random.default_rng(5))
    for p in (path, long_path):
        assert floor.is_free(p[:, :2]).all()
        inc = relative(p[:-1], p[1:])
        step = np.hypot(inc[:, 0], inc[:, 1])
        moving = step > 0
        assert moving.mean() > 0.97  # only cornered frames turn on the spot
        assert step[moving].min() >= params.step_min_m - 1e-9 and step.max() <= params.step_max_m + 1e-9
        assert np.degrees(np.abs(inc[:, 2])).max() <= params.max_turn_deg + 1e-9
    again = random_path(floor, params, np.random.default_rng(5))
    np.testing.assert_array_equal(again, long_path)


def test_odometry_errors_follow_the_noise_model():
    noise = OdometryNoise()
    inc = np.array([0.15, 0.0, np.radians(5.0)])
    draws = noise.sample(inc, np.random.default_rng(3), size=20000) - inc
    np.testing.assert_allclose(draws.std(axis=0), noise.std(inc), rtol=0.03)
    assert np.abs(draws.mean(axis=0)).max() < 3 * noise.std(inc).max() / np.sqrt(20000) * 3


def test_systematic_resampling_keeps_proportions():
    w = np.array([0.5, 0.25, 0.125, 0.125])
    idx = systematic_resample(w, 80, np.random.default_rng(4))
    np.testing.assert_array_equal(np.bincount(idx, minlength=4), [40, 20, 10, 10])


def test_mcl_converges_from_an_unknown_start_and_recovers_from_kidnapping(world):
    floor, path, noise, odometry, data = world
    protocol = ProtocolParams(kidnap_fraction=0.5, kidnap_min_distance_m=1.5, kidnap_min_after=20,
                              stable_frames=5)
    seq = kidnap_sequence(path, odometry, protocol, np.random.default_rng(6))
    assert seq.kidnapped_at == 40
    track = run_mcl(seq, data, np.arange(4), RIG, floor, noise, MCLParams(particles=150), 50,
                    np.random.default_rng(7))
    pos, yaw = errors(track.estimate, seq.truth)
    result = summarize([FrameScores(pos, yaw, track.seconds, track.matches, seq.kidnapped_at)], protocol)
    assert result["frames_to_converge"][0] is not None and result["frames_to_converge"][0] <= 5
    assert result["frames_to_recover"][0] is not None and result["frames_to_recover"][0] <= 5
    assert result["position_error_median_m"] < 0.05 and result["heading_error_median_deg"] < 1.0


def test_mcl_without_the_dual_proposal_does_not_recover(world):
    """phi = 1 is plain MCL: the particles stay where the robot was (the reason for the mixture)."""
    floor, path, noise, odometry, data = world
    protocol = ProtocolParams(kidnap_fraction=0.5, kidnap_min_distance_m=1.5, kidnap_min_after=20,
                              stable_frames=5)
    seq = kidnap_sequence(path, odometry, protocol, np.random.default_rng(6))
    rng = np.random.default_rng(8)
    track = run_mcl(seq, data, np.arange(4), RIG, floor, noise, MCLParams(particles=150, phi=1.0), 50, rng)
    pos, _ = errors(track.estimate, seq.truth)
    assert np.median(pos[seq.kidnapped_at:seq.kidnapped_at + 10]) > 0.5


@pytest.mark.parametrize("measurements", [3, 0])
def test_ekf_tracks_and_relocalizes_after_kidnapping(world, measurements):
    """After the kidnapping every measurement is gated out; after ``relocalize_after`` such frames
    the EKF restarts from a single-frame fix and tracks again (the active variant still uses at most
    ``measurements`` per frame)."""
    floor, path, noise, odometry, data = world
    protocol = ProtocolParams(kidnap_fraction=0.5, kidnap_min_distance_m=1.5, kidnap_min_after=20,
                              stable_frames=5)
    seq = kidnap_sequence(path, odometry, protocol, np.random.default_rng(6))
    params = EKFParams(measurements=measurements)
    track = run_ekf(seq, data, np.arange(4), RIG, noise, params, 50, MCLParams().likelihood,
                    np.random.default_rng(9))
    pos, yaw = errors(track.estimate, seq.truth)
    k = seq.kidnapped_at
    assert np.nanmax(pos[:k]) < 0.1 and np.nanmax(yaw[:k]) < 2.0
    if measurements:
        assert track.used[1:].max() <= measurements
    assert pos[k] > 1.0 and track.used[k] == 0  # lost right after the kidnapping: everything gated out
    result = summarize([FrameScores(pos, yaw, track.seconds, track.matches, k)], protocol)
    assert result["frames_to_recover"][0] is not None
    assert result["frames_to_recover"][0] <= params.relocalize_after + 1
    after = k + params.relocalize_after + 1
    assert np.nanmax(pos[after:]) < 0.1 and np.nanmax(yaw[after:]) < 2.0


def test_ekf_without_relocalization_stays_lost(world):
    """The reason for relocalization: without it the filter never finds the robot again (the gate
    keeps the right matches out; the wrong ones that pass as its covariance grows keep it wrong)."""
    floor, path, noise, odometry, data = world
    protocol = ProtocolParams(kidnap_fraction=0.5, kidnap_min_distance_m=1.5, kidnap_min_after=20)
    seq = kidnap_sequence(path, odometry, protocol, np.random.default_rng(6))
    track = run_ekf(seq, data, np.arange(4), RIG, noise, EKFParams(relocalize_after=10 ** 6), 50,
                    MCLParams().likelihood, np.random.default_rng(9))
    pos, _ = errors(track.estimate, seq.truth)
    assert np.nanmin(pos[seq.kidnapped_at:]) > 0.5


def test_mcl_mixture_weights_are_an_option(world):
    """Both weightings of the motion and dual samples track the synthetic world; an unknown one is refused."""
    floor, path, noise, odometry, data = world
    protocol = ProtocolParams(kidnap_fraction=0.5, kidnap_min_distance_m=1.5, kidnap_min_after=20,
                              stable_frames=5)
    seq = kidnap_sequence(path, odometry, protocol, np.random.default_rng(6))
    track = run_mcl(seq, data, np.arange(4), RIG, floor, noise, MCLParams(particles=150, mixture="separate"), 50,
                    np.random.default_rng(7))
    pos, yaw = errors(track.estimate, seq.truth)
    result = summarize([FrameScores(pos, yaw, track.seconds, track.matches, seq.kidnapped_at)], protocol)
    assert result["frames_to_recover"][0] is not None and result["frames_to_recover"][0] <= 5
    with pytest.raises(ValueError, match="mixture"):
        run_mcl(seq, data, np.arange(4), RIG, floor, noise, MCLParams(mixture="mean"), 50, np.random.default_rng(7))


def _region_world(rng):
    """A region database over the synthetic room (random 128-D descriptors, one per point; pose
    nodes on a 0.5 m grid; overlapping 2 m blocks, each holding the 40 points nearest its centre)
    and a function giving a frame's images (visible points plus 20 clutter keypoints each)."""
    points = wall_points(rng, 400)
    desc = rng.normal(0, 1, (len(points), 128)).astype(np.float32)
    gx, gy = np.meshgrid(np.arange(0.5, 5.51, 0.5), np.arange(0.5, 3.51, 0.5), indexing="ij")
    node_xy = np.c_[gx.ravel(), gy.ravel()]
    nodes, rows = [], []
    for cx in np.arange(1.0, 5.01, 1.0):
        for cy in np.arange(1.0, 3.01, 1.0):
            nodes.append(np.flatnonzero((np.abs(node_xy[:, 0] - cx) <= 1.0) & (np.abs(node_xy[:, 1] - cy) <= 1.0)))
            rows.append(np.sort(np.argsort(np.hypot(points[:, 0] - cx, points[:, 1] - cy))[:40]))
    regions = make_regions(tuple(rows), np.full(len(rows), 40), tuple(nodes), np.arange(len(node_xy)), node_xy)
    db = LandmarkDatabase("regions", np.arange(len(points)), points, desc, np.arange(len(points)), regions)

    def frame(pose, frame_rng):
        kps, descs = [], []
        for c in range(len(RIG.offsets_deg)):
            uv, depth = project(RIG, pose[None], np.full(len(points), c), points)
            uv, depth = uv[0], depth[0]
            idx = np.flatnonzero((depth > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < CAMERA.width)
                                 & (uv[:, 1] >= 0) & (uv[:, 1] < CAMERA.height))
            clutter = frame_rng.uniform([0, 0], [CAMERA.width, CAMERA.height], (20, 2))
            kps.append(np.vstack([uv[idx] + frame_rng.normal(0, 1.0, (len(idx), 2)), clutter]))
            descs.append(np.vstack([desc[idx] + frame_rng.normal(0, 0.1, (len(idx), 128)),
                                    frame_rng.normal(0, 1, (20, 128))]).astype(np.float32))
        return Query(tuple(kps), tuple(descs), RIG.offsets_deg)

    return db, frame


def test_region_switching_searches_the_clouds_regions_and_falls_back_after_kidnapping(world):
    floor, path, noise, odometry, _ = world
    rng = np.random.default_rng(12)
    db, frame = _region_world(rng)
    frames = [frame(p, rng) for p in path]
    protocol = ProtocolParams(kidnap_fraction=0.5, kidnap_min_distance_m=1.5, kidnap_min_after=20,
                              stable_frames=5)
    seq = kidnap_sequence(path, odometry, protocol, np.random.default_rng(6))
    track = run_mcl_switching(seq, frames, np.arange(4), db, RIG, floor, noise, MCLParams(particles=150),
                              SwitchParams(), 50, 0.8, np.random.default_rng(7))
    pos, yaw = errors(track.estimate, seq.truth)
    result = summarize([FrameScores(pos, yaw, track.seconds, track.matches, seq.kidnapped_at, track.searched)],
                       protocol)
    assert result["frames_to_converge"][0] is not None and result["frames_to_converge"][0] <= 5
    assert result["frames_to_recover"][0] is not None and result["frames_to_recover"][0] <= 5
    assert result["position_error_median_m"] < 0.05
    local = track.used.astype(bool)
    assert not local[0] and local.mean() > 0.7  # global at the start, local once located
    whole = db.n_descriptors * 4
    assert (track.searched[~local] == whole).all() and track.searched[local].mean() < 0.8 * whole
    k = seq.kidnapped_at
    assert not local[k:k + 3].all()  # carried away: the cloud's regions explain nothing, back to global


def test_region_switching_needs_a_region_database(world):
    floor, path, noise, odometry, data = world
    rng = np.random.default_rng(12)
    db, frame = _region_world(rng)
    flat = LandmarkDatabase("flat", db.point_id, db.xyz, db.descriptors, db.descriptor_point)
    seq = kidnap_sequence(path[:5], odometry[:4], ProtocolParams(kidnap_fraction=0.0), np.random.default_rng(0))
    with pytest.raises(ValueError, match="region structure"):
        run_mcl_switching(seq, [frame(p, rng) for p in path[:5]], np.arange(4), flat, RIG, floor, noise,
                          MCLParams(particles=50), SwitchParams(), 10, 0.8, np.random.default_rng(0))


def test_tracking_database_names():
    from landmarkdb.tracking.databases import region_setting
    assert region_setting("full") is None
    assert region_setting("SC+LS_k8_e1") == "SC+LS_k8_e1"
    assert region_setting("kcover_SC+LS_k4_e0_views") == "SC+LS_k4_e0_views"
    assert region_setting("ilp_B.2_k6_e1") == "B.2_k6_e1"
    with pytest.raises(ValueError, match="not full, a region setting"):
        region_setting("kmeans_SC+LS")


def test_dead_reckoning_drifts_from_the_true_start(world):
    _, path, _, odometry, _ = world
    seq = kidnap_sequence(path, odometry, ProtocolParams(kidnap_fraction=0.0), np.random.default_rng(0))
    pos, _ = errors(run_dead_reckoning(seq).estimate, seq.truth)
    assert pos[0] == 0 and 0 < pos[-1]


def test_kidnapping_splices_a_distant_frame_and_keeps_the_reported_step(world):
    _, path, _, odometry, _ = world
    params = ProtocolParams(kidnap_fraction=0.5, kidnap_min_distance_m=1.5, kidnap_min_after=20)
    seq = kidnap_sequence(path, odometry, params, np.random.default_rng(10))
    k, j = seq.kidnapped_at, seq.frames[seq.kidnapped_at]
    assert np.hypot(*(path[j, :2] - path[k - 1, :2])) >= 1.5
    np.testing.assert_array_equal(seq.odometry[k], odometry[k - 1])  # the step it would have made
    np.testing.assert_array_equal(seq.frames[k:], np.arange(j, len(path)))


def test_settling_needs_a_stable_run_of_frames():
    within = np.array([0, 1, 0, 1, 1, 1, 0, 1, 1], bool)
    assert settled_at(within, 0, 9, 3) == 3
    assert settled_at(within, 6, 9, 3) == 7  # the segment ends after two: enough
    assert settled_at(np.zeros(5, bool), 0, 5, 2) is None


def test_recording_round_trip_and_bad_input(tmp_path, world):
    from landmarkdb.errors import InputError
    from landmarkdb.tracking.recording import (frames_csv, image_name, images_csv, read_recording,
                                               render_plan, rig_yaml)

    _, path, _, odometry, _ = world
    images, _ = render_plan(path[:5], [0.0, 180.0], 1.0, {"position_m": 0.0, "yaw_deg": 0.0, "tilt_deg": 0.0},
                            0.0, np.random.default_rng(0))
    (tmp_path / "images").mkdir()
    for name in images.column("image").to_pylist():
        (tmp_path / "images" / name).write_bytes(b"")
    (tmp_path / "frames.csv").write_text(frames_csv(path[:5], odometry[:4]))
    (tmp_path / "images.csv").write_text(images_csv(images))
    (tmp_path / "rig.yaml").write_text(rig_yaml(1.0, [0.0, 180.0]))
    rec = read_recording(tmp_path)
    np.testing.assert_allclose(rec.truth, path[:5], atol=1e-12)
    np.testing.assert_allclose(rec.odometry, odometry[:4], atol=1e-12)
    assert rec.offsets_deg == (0.0, 180.0) and image_name(0, 1) in rec.images.column("image").to_pylist()
    text = (tmp_path / "frames.csv").read_text().splitlines()
    text[3] = text[3].replace(text[3].split(",")[4], "fast")
    (tmp_path / "frames.csv").write_text("\n".join(text) + "\n")
    with pytest.raises(InputError, match="frames.csv: line 4: column 'odo_dx' must be a number"):
        read_recording(tmp_path)
