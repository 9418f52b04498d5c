"""The one level-camera convention: world_from_cam and its vectorised level form agree."""

import numpy as np

from landmarkdb.camera import level_world_from_cam, world_from_cam


def test_level_form_is_world_from_cam_without_pitch_and_roll():
    yaws = np.linspace(-180.0, 180.0, 25)
    np.testing.assert_allclose(level_world_from_cam(yaws), [world_from_cam(y) for y in yaws], atol=1e-12)


def test_a_level_camera_looks_along_its_heading_with_image_y_down():
    R = world_from_cam(90.0)
    np.testing.assert_allclose(R[:, 2], [0.0, 1.0, 0.0], atol=1e-12)   # optical axis: +y at yaw 90
    np.testing.assert_allclose(R[:, 1], [0.0, 0.0, -1.0], atol=1e-12)  # image y: down
    np.testing.assert_allclose(R[:, 0], [1.0, 0.0, 0.0], atol=1e-12)   # image x: right of +y is +x
