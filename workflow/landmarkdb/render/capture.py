"""The capture plan of a rendered dataset: nominal grid poses and the true, jittered cameras.

All images of one pose share its true position (the robot stands still and turns); each image
has its own small yaw, pitch and roll error and exposure gain. Everything is seeded.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
from scipy.spatial.transform import Rotation

from ..camera import world_from_cam
from ..dataset import POSES_CSV_SCHEMA

CAMERA_COLUMNS = ("image", "pose", "qw", "qx", "qy", "qz", "tx", "ty", "tz", "center_x", "center_y",
                  "center_z", "yaw_deg", "pitch_deg", "roll_deg", "gain")
CAMERAS_SCHEMA = pa.schema([("image", pa.string()), ("pose", pa.int32())]
                           + [(c, pa.float64()) for c in CAMERA_COLUMNS[2:]])


def plan(preset: dict) -> tuple[pa.Table, pa.Table]:
    """(poses table in the dataset format, true cameras table) for a render preset.

    Pose ids run over grid_j then grid_i (pose = grid_j * nx + grid_i); images are named
    ``p<pose>_h<heading>.png``. The cameras table holds cam_from_world as a w-first quaternion
    and translation, the camera centre, and the exposure gain and noise seed of each image.
    """
    nx, ny = (int(v) for v in preset["grid"]["shape"])
    spacing = float(preset["grid"]["spacing"])
    ox, oy = (float(v) for v in preset["grid"]["origin"])
    headings = [float(h) for h in preset["headings_deg"]]
    jit, expo = preset["jitter"], preset["exposure"]
    z0 = float(preset["camera"]["height_m"])
    rng = np.random.default_rng([int(preset["seed"]), 1])

    rows: dict[str, list] = {c: [] for c in POSES_CSV_SCHEMA.names}
    views: dict[str, list] = {c: [] for c in ("image", "pose", "centre", "yaw", "pitch", "roll", "gain")}
    for j in range(ny):
        for i in range(nx):
            pose = j * nx + i
            x, y = ox + i * spacing, oy + j * spacing
            centre = np.array([x, y, z0]) + rng.normal(0.0, jit["position_m"], 3)
            for h in headings:
                name = f"p{pose:04d}_h{int(round(h)) % 360:03d}.png"
                yaw = h + rng.normal(0.0, jit["yaw_deg"])
                pitch, roll = rng.normal(0.0, jit["tilt_deg"], 2)
                gain = float(np.clip(1.0 + rng.normal(0.0, expo["gain_sigma"]), 0.5, 1.5))
                for key, val in zip(POSES_CSV_SCHEMA.names, (name, pose, i, j, x, y, h % 360)):
                    rows[key].append(val)
                for key, val in zip(views, (name, pose, centre, yaw, pitch, roll, gain)):
                    views[key].append(val)
    return pa.table(rows, schema=POSES_CSV_SCHEMA), cameras_table(**views)


def cameras_table(image: list[str], pose: list[int], centre: list[np.ndarray], yaw: list[float],
                  pitch: list[float], roll: list[float], gain: list[float]) -> pa.Table:
    """The true-cameras table (gt/cameras.parquet) of images with the given camera centres (m),
    yaw, pitch and roll (deg; :func:`world_from_cam`) and exposure gains."""
    cams: dict[str, list] = {c: [] for c in CAMERA_COLUMNS}
    for row in zip(image, pose, centre, yaw, pitch, roll, gain):
        name, pose_id, c, yaw_deg, pitch_deg, roll_deg, g = row
        R_cw = world_from_cam(yaw_deg, pitch_deg, roll_deg).T
        t_cw = -R_cw @ c
        qx, qy, qz, qw = Rotation.from_matrix(R_cw).as_quat(canonical=True)
        for key, val in zip(cams, (name, pose_id, qw, qx, qy, qz, *t_cw, *c, yaw_deg, pitch_deg,
                                   roll_deg, g)):
            cams[key].append(float(val) if key not in ("image", "pose") else val)
    return pa.table(cams, schema=CAMERAS_SCHEMA)


def camera_pose(cameras: pa.Table, row: int) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) of cam_from_world for one row of a true-cameras table."""
    q = [cameras.column(c)[row].as_py() for c in ("qx", "qy", "qz", "qw")]
    t = np.array([cameras.column(c)[row].as_py() for c in ("tx", "ty", "tz")])
    return Rotation.from_quat(q).as_matrix(), t
