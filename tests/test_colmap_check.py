"""COLMAP round trip on synthetic views: our keypoints and matches in, poses out."""

from __future__ import annotations

import numpy as np
import pycolmap
import pytest
from synthetic_views import make_views

from landmarkdb.camera import Camera
from landmarkdb.poses.colmap import (colmap_camera, component_pairs, image_components,
                                     map_database, metric_poses, reconstruction_poses,
                                     write_database)
from landmarkdb.errors import InputError
from landmarkdb.poses.motion import class_correspondences
from landmarkdb.poses.metrics import compare


@pytest.fixture(scope="module")
def database(tmp_path_factory):
    views = make_views(np.random.default_rng(0), grid=(4, 3), headings=(0.0,), noise_px=0.3)
    img, kp, cls = views.class_rows()
    corr = class_correspondences(img, kp, cls, views.pose_of_image, 20, 0)
    camera = Camera(views.width, views.height, views.K[0, 0], views.K[1, 1], views.K[0, 2],
                    views.K[1, 2])
    names = [f"im{i:02d}.png" for i in range(views.n_images)]
    root = tmp_path_factory.mktemp("colmap")
    matches = [np.c_[corr.matches(k)] for k in range(len(corr))]
    summary = write_database(root / "database.db", camera, names, views.xy, corr.a, corr.b,
                             matches, min_num_inliers=15, max_error_px=4.0, seed=0)
    (root / "images").mkdir()
    return views, camera, names, corr, root, summary


def test_camera_uses_colmaps_pixel_convention():
    cam = colmap_camera(Camera(640, 480, 500.0, 501.0, 319.5, 239.5))
    assert cam.model == pycolmap.CameraModelId.PINHOLE
    assert np.allclose(cam.params, [500.0, 501.0, 320.0, 240.0])
    # the same ray: OpenCV pixel (0, 0) is COLMAP pixel (0.5, 0.5)
    assert np.allclose(cam.cam_from_img(np.array([[0.5, 0.5]])),
                       [[-319.5 / 500.0, -239.5 / 501.0]])


def test_database_holds_our_keypoints_and_matches(database):
    views, _, names, corr, root, summary = database
    db = pycolmap.Database.open(root / "database.db")
    try:
        assert db.num_images() == len(names) and db.num_cameras() == 1
        image = db.read_image_with_name(names[3])
        assert np.allclose(db.read_keypoints(image.image_id)[:, :2], views.xy[3] + 0.5,
                           atol=1e-4)
        assert db.num_matched_image_pairs() == len(corr)
        assert summary["verified_pairs"] == len(corr)
        id_a = db.read_image_with_name(names[corr.a[0]]).image_id
        id_b = db.read_image_with_name(names[corr.b[0]]).image_id
        assert np.array_equal(db.read_matches(id_a, id_b), np.c_[corr.matches(0)])
    finally:
        db.close()


@pytest.mark.parametrize("mapper", ["incremental", "global"])
def test_mappers_reconstruct_the_synthetic_views(database, mapper):
    views, _, names, _, root, _ = database
    models, seconds = map_database(mapper, root / "database.db", root / "images", root / mapper,
                                   threads=1, seed=0)
    assert seconds > 0 and (root / mapper / "0" / "images.bin").exists()
    assert len(models) == 1
    q, c, reg = reconstruction_poses(models[0], names)
    assert reg.all()
    truth = (views.q_cam_from_world, views.centres, np.ones(len(names), dtype=bool))
    m = compare(q, c, reg, *truth)
    assert m["rot_err_deg_median"] < 0.2 and m["pos_err_m_median"] < 0.01
    targets = np.c_[views.nominal_xy[views.pose_of_image], np.zeros(len(names))]
    _, cm, regm, which = metric_poses(models, names, targets)
    assert regm.all() and (which == 0).all()
    assert np.median(np.linalg.norm(cm - targets, axis=1)) < 0.05


def test_mapper_options_are_set_by_name_and_unknown_ones_refused(database, tmp_path):
    _, _, names, _, root, _ = database
    options = {"mapper.ba_num_iterations": 1, "mapper.skip_retriangulation": True}
    models, _ = map_database("global", root / "database.db", root / "images", tmp_path / "a",
                             threads=1, seed=0, options=options)
    assert reconstruction_poses(models[0], names)[2].all()
    with pytest.raises(InputError, match="poses.colmap.global: .* option 'mapper.no_such_option'"):
        map_database("global", root / "database.db", root / "images", tmp_path / "b",
                     threads=1, seed=0, options={"mapper.no_such_option": 1})


def test_no_model_registers_nothing():
    q, c, reg, which = metric_poses([], ["a", "b", "c"], np.zeros((3, 3)))
    assert not reg.any() and np.isnan(q).all() and np.isnan(c).all() and (which == -1).all()


def test_components_of_the_image_graph():
    # images 0-1-2 and 3-4 are linked; the pair 2-5 has too few matches, image 6 has none
    a, b = np.array([1, 0, 3, 2]), np.array([2, 1, 4, 5])
    matches = [np.zeros((n, 2), np.uint32) for n in (20, 30, 15, 14)]
    assert image_components(7, a, b, matches, min_num_inliers=15) == [[0, 1, 2], [3, 4]]
    la, lb, lm = component_pairs([3, 4], a, b, matches)
    assert la.tolist() == [0] and lb.tolist() == [1] and len(lm) == 1 and len(lm[0]) == 15
