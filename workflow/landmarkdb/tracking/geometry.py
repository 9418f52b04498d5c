"""Planar robot poses (x, y, yaw) and the camera rig they carry.

A pose is ``(x, y, yaw)`` in the world floor frame (metres, radians counter-clockwise from +x);
an odometry increment ``(dx, dy, dyaw)`` is the motion in the frame of the pose it starts from.
The rig is the database's sensing model: level pinhole cameras at one height on the robot's
vertical axis, turned by fixed heading offsets from the robot's heading (SPEC §0: the robot turns
in place; a moving robot carries the same set of cameras). Camera axes follow
:func:`landmarkdb.render.capture.world_from_cam`, the project's one level-camera convention.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..camera import Camera, world_from_cam

# R_world_from_cam of a level camera with yaw 0: its forward axis is the robot frame's +x
_BASE = world_from_cam(0.0)


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def compose(pose: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``pose ⊕ delta``: the pose reached by moving ``delta`` in the frame of ``pose`` (broadcasts)."""
    pose, delta = np.asarray(pose, float), np.asarray(delta, float)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    return np.stack([pose[..., 0] + c * delta[..., 0] - s * delta[..., 1],
                     pose[..., 1] + s * delta[..., 0] + c * delta[..., 1],
                     wrap(pose[..., 2] + delta[..., 2])], axis=-1)


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The increment from pose ``a`` to pose ``b`` in the frame of ``a`` (``a ⊕ relative(a, b) = b``)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap(b[..., 2] - a[..., 2])], axis=-1)


@dataclass(frozen=True)
class Rig:
    """Level cameras at ``height_m`` above the floor, turned by ``offsets_deg`` from the heading."""

    camera: Camera
    height_m: float
    offsets_deg: tuple[float, ...]

    @property
    def offsets(self) -> np.ndarray:
        return np.radians(np.asarray(self.offsets_deg, float))

    def cam_from_world(self, pose: np.ndarray, cam: int) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) of camera ``cam`` on the robot at ``pose`` (X_cam = R X_world + t)."""
        R_wc = world_from_cam(float(np.degrees(pose[2])) + self.offsets_deg[cam])
        centre = np.array([pose[0], pose[1], self.height_m])
        return R_wc.T, -R_wc.T @ centre


def project(rig: Rig, poses: np.ndarray, cams: np.ndarray, points: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (P, M, 2) and depths (P, M) of the world ``points`` (M, 3), each seen by rig camera
    ``cams`` (M,), from every robot pose of ``poses`` (P, 3). Vectorised over poses and points:
    the particle filter projects every match under every particle."""
    poses = np.atleast_2d(np.asarray(poses, float))
    yaw = poses[:, 2:3] + rig.offsets[np.asarray(cams, int)][None, :]
    dx = points[None, :, 0] - poses[:, 0:1]
    dy = points[None, :, 1] - poses[:, 1:2]
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.stack([c * dx + s * dy, -s * dx + c * dy,
                      np.broadcast_to(points[None, :, 2] - rig.height_m, dx.shape)], axis=-1)
    pc = local @ _BASE  # camera coordinates: R_cam_from_local = BASE^T, applied to row vectors
    depth = pc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.stack([rig.camera.fx * pc[..., 0] / depth + rig.camera.cx,
                       rig.camera.fy * pc[..., 1] / depth + rig.camera.cy], axis=-1)
    return uv, depth


def project_jacobian(rig: Rig, pose: np.ndarray, cams: np.ndarray, points: np.ndarray,
                     step: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixels (M, 2), depths (M,) and the Jacobian d uv / d pose (M, 2, 3) at one pose
    (central differences over the vectorised :func:`project`: six extra projections)."""
    pose = np.asarray(pose, float)
    probes = np.vstack([pose, pose + step * np.eye(3), pose - step * np.eye(3)])
    uv, depth = project(rig, probes, cams, points)
    J = (uv[1:4] - uv[4:7]).transpose(1, 2, 0) / (2 * step)
    return uv[0], depth[0], J
