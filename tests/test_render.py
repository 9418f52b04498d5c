"""Renderer geometry: projection, occlusion, pixel -> 3-D ground truth, capture plan, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from landmarkdb.camera import Camera
from landmarkdb.render.capture import camera_pose, plan, world_from_cam
from landmarkdb.render.raycast import (TexturePyramids, _render_reference, in_view, project, raycast, render_image,
                                      visible)
from landmarkdb.render.room import build_room
from landmarkdb.render.scene import Scene, Surface
from landmarkdb.render.textures import all_textures

TPM = 200


def _dot_wall(dot_yz: tuple[float, float], radius_texels: int = 4):
    """A white wall x = 3 (facing -x, texture mirrored in y) with one black disc at (y, z)."""
    import cv2

    wall = Surface("wall", 0, 3.0, 1, 2, (-4.0, 4.0), (-1.0, 3.0), -1, u_flip=True)
    scene = Scene([wall], [], [], ambient=1.0, texels_per_m=TPM, size=(3.0, 4.0, 2.0), seed=0)
    tex = np.full((4 * TPM, 8 * TPM, 3), 255, np.uint8)
    col = (wall.u_range[1] - dot_yz[0]) * TPM - 0.5  # mirrored texture columns
    row = (wall.v_range[1] - dot_yz[1]) * TPM - 0.5
    shift = 4  # sub-texel accurate disc centre
    cv2.circle(tex, (int(round(col * 16)), int(round(row * 16))), radius_texels * 16, (0, 0, 0), -1,
               cv2.LINE_AA, shift)
    return scene, TexturePyramids([tex])


def _dark_centroid(img: np.ndarray) -> np.ndarray:
    w = 255.0 - img.mean(axis=2)
    w[w < 5] = 0
    ys, xs = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    return np.array([(w * xs).sum() / w.sum(), (w * ys).sum() / w.sum()])


@pytest.mark.parametrize("yaw,pitch,roll", [(0.0, 0.0, 0.0), (4.0, 1.5, -2.0), (-8.0, -1.0, 3.0)])
def test_known_point_projects_to_expected_pixel(yaw, pitch, roll):
    point = np.array([3.0, 0.35, 1.25])
    scene, pyr = _dot_wall((point[1], point[2]))
    camera = Camera.from_hfov(320, 240, 60.0)
    centre = np.array([0.2, 0.1, 1.0])
    R_cw = world_from_cam(yaw, pitch, roll).T
    t_cw = -R_cw @ centre
    img = render_image(scene, pyr, camera, R_cw, t_cw, supersampling=3)
    uv, depth = project(camera, R_cw, t_cw, point[None])
    assert depth[0] > 0
    assert np.linalg.norm(_dark_centroid(img) - uv[0]) < 0.1  # pixels


def test_camera_looks_along_its_heading():
    for yaw in (0.0, 90.0, 180.0, 270.0, 33.0):
        forward = world_from_cam(yaw)[:, 2]
        assert np.allclose(forward, [np.cos(np.radians(yaw)), np.sin(np.radians(yaw)), 0.0])
        assert np.allclose(world_from_cam(yaw)[:, 1], [0, 0, -1])  # image y points down


def test_point_behind_obstacle_is_occluded(tiny_preset):
    scene = build_room(tiny_preset)
    camera = Camera.from_hfov(320, 240, 60.0)
    x0, y0, x1, y1, h = tiny_preset["obstacles"][0]
    box_centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, h / 2])
    centre = np.array([x0 - 1.0, (y0 + y1) / 2, 0.5])  # in front of the box's west face, low
    R_cw = world_from_cam(0.0).T
    t_cw = -R_cw @ centre
    wall_point = centre + (box_centre - centre) * (scene.size[0] - centre[0]) / (box_centre[0] - centre[0])
    assert np.isclose(wall_point[0], scene.size[0])  # on the east wall, straight behind the box
    box_point = np.array([x0, box_centre[1], box_centre[2]])
    vis = visible(scene, camera, R_cw, t_cw, np.array([wall_point, box_point]))
    assert vis.tolist() == [False, True]
    uv, _ = project(camera, R_cw, t_cw, wall_point[None])
    pts, surf, depth = raycast(scene, camera, R_cw, t_cw, uv)
    assert scene.surfaces[surf[0]].name == "box0_west"
    assert np.isclose(pts[0, 0], x0) and depth[0] < wall_point[0] - centre[0]


def test_pixel_to_3d_round_trip(tiny_preset):
    scene = build_room(tiny_preset)
    poses, cameras = plan(tiny_preset)
    camera = Camera.from_hfov(320, 240, 60.0)
    rng = np.random.default_rng(0)
    for row in (0, 7, 25, 46):
        R, t = camera_pose(cameras, row)
        uv = rng.uniform([0, 0], [camera.width - 1, camera.height - 1], (500, 2))
        pts, surf, depth = raycast(scene, camera, R, t, uv)
        assert (surf >= 0).all()  # a closed room: every ray hits something
        back, z = project(camera, R, t, pts)
        assert np.abs(back - uv).max() < 1e-6
        assert np.allclose(z, depth)
        # the points lie on the planes of the surfaces they were attributed to
        axis = np.array([scene.surfaces[s].axis for s in surf])
        offset = np.array([scene.surfaces[s].offset for s in surf])
        assert np.allclose(pts[np.arange(len(pts)), axis], offset)


def test_capture_plan(tiny_preset):
    poses, cameras = plan(tiny_preset)
    nx, ny = tiny_preset["grid"]["shape"]
    heads = tiny_preset["headings_deg"]
    assert poses.num_rows == nx * ny * len(heads) == cameras.num_rows
    pose = np.asarray(poses.column("pose"))
    centre = np.c_[cameras.column("center_x"), cameras.column("center_y"), cameras.column("center_z")]
    for p in np.unique(pose):  # images of one pose share the true position
        assert np.ptp(centre[pose == p], axis=0).max() == 0
    nominal = np.c_[poses.column("x"), poses.column("y")]
    err = np.linalg.norm(centre[:, :2] - nominal, axis=1)
    assert 0 < err.max() < 5 * tiny_preset["jitter"]["position_m"] * np.sqrt(2)
    for i in range(cameras.num_rows):
        R, t = camera_pose(cameras, i)
        assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1)
        assert np.allclose(-R.T @ t, centre[i])
        yaw_true = np.degrees(np.arctan2(R.T[1, 2], R.T[0, 2]))  # heading of the optical axis
        d = (yaw_true - poses.column("yaw_deg")[i].as_py() + 180) % 360 - 180
        assert abs(d) < 5 * tiny_preset["jitter"]["yaw_deg"] + 1e-9
    q = np.c_[cameras.column("qx"), cameras.column("qy"), cameras.column("qz"), cameras.column("qw")]
    R0, _ = camera_pose(cameras, 0)
    assert np.allclose(Rotation.from_quat(q[0]).as_matrix(), R0)


def test_rendering_is_deterministic_and_textured(tiny_preset):
    scene = build_room(tiny_preset)
    pyr = TexturePyramids(all_textures(scene))
    pyr2 = TexturePyramids(all_textures(build_room(tiny_preset)))
    assert np.array_equal(pyr.buffer, pyr2.buffer)
    _, cameras = plan(tiny_preset)
    camera = Camera.from_hfov(160, 120, 60.0)
    R, t = camera_pose(cameras, 3)
    a = render_image(scene, pyr, camera, R, t, 2)
    b = render_image(scene, pyr2, camera, R, t, 2)
    assert np.array_equal(a, b)
    assert a.std() > 10  # not a flat image


def test_repeated_designs_are_labelled(tiny_preset):
    scene = build_room(tiny_preset)
    rep = scene.repeated_designs()
    posters = [e for e in scene.elements if e.kind == "poster"]
    twice = {e.design for e in posters if sum(f.design == e.design for f in posters) > 1}
    assert len(twice) == tiny_preset["textures"]["repeated_posters"]
    assert twice <= rep and 100 in rep  # 100: the tiled floor
    e = next(e for e in posters if e.design in twice)
    s = scene.surfaces[e.surface]
    p = np.zeros((1, 3))
    p[0, s.axis] = s.offset
    p[0, s.u_axis] = np.mean(e.u_range)
    p[0, s.v_axis] = np.mean(e.v_range)
    label, repeated = scene.texture_labels(np.array([e.surface]), p)
    assert scene.elements[label[0]].design == e.design and repeated[0]


def test_tiles_and_culling_keep_every_pixel(tiny_preset):
    """render_image intersects only the surfaces in_view and fills single-surface tiles without
    depth tests: every camera of the plan gives the pixels of the reference render that tests
    every pixel corner against every surface, up to the interpolated mip level and light (well
    under one grey level, a hundredth on average), and some cameras do skip
    surfaces (those behind them or beside the frustum)."""
    scene = build_room(tiny_preset)
    pyr = TexturePyramids(all_textures(scene))
    _, cameras = plan(tiny_preset)
    camera = Camera.from_hfov(160, 120, 60.0)
    rects = scene.rect_array()
    lights = np.array([[*li.position, li.intensity] for li in scene.lights], np.float64).reshape(-1, 4)
    seen = []
    for i in range(cameras.num_rows):
        R, t = camera_pose(cameras, i)
        R_wc = np.ascontiguousarray(R.T)
        every = _render_reference(R_wc, -R_wc @ t, camera.fx, camera.fy, camera.cx, camera.cy,
                                  camera.width, camera.height, 2, rects, float(scene.texels_per_m),
                                  pyr.buffer, pyr.meta, pyr.n_levels, lights, float(scene.ambient))
        fast = render_image(scene, pyr, camera, R, t, 2)
        assert np.abs(fast - every).max() < 1.0, i
        assert np.abs(fast - every).mean() < 0.02, i  # against sensor noise of 1 grey level
        seen.append(len(in_view(rects, camera, R, t)))
    assert max(seen) < len(rects) and min(seen) >= 1
