"""Absolute pose of a level camera (or a rig of level cameras) at known height: x, y and yaw.

The robot's camera is level at a known height h, so a pose has three unknowns: the centre
(x, y) and the base yaw θ; a rig's image i looks at yaw θ + o_i (known offsets o_i: the database
headings). Convention: ``capture.world_from_cam`` (yaw from +x towards +y, world z up).

**Per correspondence.** A pixel (u, v) with a = (u − cx)/fx, b = (v − cy)/fy has, in the
world, the direction R_z(θ + o) (1, −a, −b): horizontal azimuth θ + o + α with α = −atan(a)
and elevation tan β = −b / √(1 + a²). A point P at height Z therefore lies at horizontal range
ρ = (Z − h) / tan β from the centre, valid when positive.

**Minimal sample: two correspondences** (four equations, three unknowns). Let e_i be the unit
bearing of point i in the base frame (angle o_i + α_i). The range of the point whose elevation
is better conditioned, i (smallest dρ/dβ = (ρ² + (Z − h)²)/|Z − h|), is taken from its
elevation; both azimuths are used exactly. The horizontal distance D = |P_j − P_i| and the
angle between e_i and e_j give, by the law of cosines, ρ_j² − 2 ρ_i ρ_j (e_i·e_j) + ρ_i² − D² = 0:
ρ_j = ρ_i c ± √(D² − ρ_i² (1 − c²)), c = e_i·e_j; of two positive roots the one nearer the
range from j's own elevation is kept (that is where the fourth equation enters). Then
v = ρ_j e_j − ρ_i e_i is P_j − P_i in the base frame, so θ = ∠(P_j − P_i) − ∠v and
(x, y) = P_i − R(θ) ρ_i e_i. No solution: no valid range, negative discriminant, no positive
root, or P_i, P_j on one vertical line. Noise-free data give the exact pose (tested, single camera
and rig).

**Robust estimate.** ``skimage.measure.ransac`` (seeded) over the minimal solver, inliers by
reprojection error in pixels; its final fit on the consensus set starts from a weighted 2-D
Procrustes of all ranged points (``_pose_from_set``). Then (x, y, θ) is refined on the
reprojection error of the inliers with a soft-L1 loss (``scipy.optimize.least_squares``, scale =
the inlier threshold) and the inliers are recounted on all matches. Refining on all matches
instead drifted away from a correct pose on room (soft-L1 still grows linearly, and with 80 %
wrong matches their pull wins).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation
from skimage.measure import ransac

from ..camera import Camera, world_from_cam
from .pnp import PoseResult

_LEVEL = world_from_cam(0.0)
_BEHIND_PX = 1e4  # reprojection error of a point behind the camera (px)


def view_angles(uv: np.ndarray, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """(azimuth α relative to the camera's heading, tan of the elevation β) of OpenCV pixels."""
    a = (np.asarray(uv, np.float64)[:, 0] - camera.cx) / camera.fx
    b = (np.asarray(uv, np.float64)[:, 1] - camera.cy) / camera.fy
    return -np.arctan(a), -b / np.sqrt(1.0 + a * a)


def minimal_pose(uv: np.ndarray, xyz: np.ndarray, offset_rad: np.ndarray, camera: Camera,
                 height: float) -> np.ndarray | None:
    """(x, y, θ in rad) from two correspondences (module doc), or None."""
    alpha, tan_beta = view_angles(uv, camera)
    az = alpha + offset_rad
    e = np.c_[np.cos(az), np.sin(az)]
    dz = xyz[:, 2] - height
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = dz / tan_beta
        valid = np.isfinite(rho) & (rho > 0)
        sens = np.where(valid, (rho ** 2 + dz ** 2) / np.abs(dz), np.inf)
    if not valid.any():
        return None
    i = int(np.argmin(sens))
    j = 1 - i
    d = xyz[j, :2] - xyz[i, :2]
    c = float(e[i] @ e[j])
    disc = float(d @ d) - rho[i] ** 2 * (1.0 - c * c)
    if disc < 0:
        return None
    roots = rho[i] * c + np.array([-1.0, 1.0]) * np.sqrt(disc)
    roots = roots[roots > 0]
    if len(roots) == 0:
        return None
    if len(roots) == 2:
        if not valid[j]:
            return None
        roots = roots[[int(np.argmin(np.abs(roots - rho[j])))]]
    v = roots[0] * e[j] - rho[i] * e[i]
    if np.hypot(*v) < 1e-9 or np.hypot(*d) < 1e-9:
        return None
    theta = np.arctan2(d[1], d[0]) - np.arctan2(v[1], v[0])
    ct, st = np.cos(theta), np.sin(theta)
    centre = xyz[i, :2] - rho[i] * np.array([ct * e[i, 0] - st * e[i, 1], st * e[i, 0] + ct * e[i, 1]])
    return np.array([centre[0], centre[1], np.arctan2(st, ct)])


def reprojection(pose: np.ndarray, uv: np.ndarray, xyz: np.ndarray, offset_rad: np.ndarray,
                 camera: Camera, height: float, jacobian: bool = False):
    """(n, 2) pixel residuals predicted − observed at pose (x, y, θ); _BEHIND_PX behind a camera.
    With ``jacobian``: also d residual / d (x, y, θ), (n, 2, 3) (zero behind a camera)."""
    centre = np.array([pose[0], pose[1], height])
    out = np.empty((len(uv), 2))
    jac = np.zeros((len(uv), 2, 3)) if jacobian else None
    offsets = np.unique(offset_rad)
    # one vectorized rotation for every heading: world_from_cam(yaw) = R_z(yaw) @ world_from_cam(0)
    R = Rotation.from_euler("z", (pose[2] + offsets)[:, None]).as_matrix() @ _LEVEL
    for o, R_wc in zip(offsets, R):
        at = offset_rad == o
        d = xyz[at] - centre
        p = d @ R_wc  # rows: R_cam_from_world p
        ahead = p[:, 2] > 1e-6
        res = np.full((int(at.sum()), 2), _BEHIND_PX)
        res[ahead] = camera.project(p[ahead]) - uv[at][ahead]
        out[at] = res
        if jacobian:
            jac[np.flatnonzero(at)[ahead]] = _projection_jacobian(camera, p[ahead], d[ahead], R_wc)
    return (out, jac) if jacobian else out


def _projection_jacobian(camera: Camera, p: np.ndarray, d: np.ndarray, R_wc: np.ndarray) -> np.ndarray:
    """d pixel / d (x, y, θ), (m, 2, 3), of camera points p = d R_wc (d = X − centre, rows).

    dp/dx, dp/dy = −(row 0, row 1 of R_wc); R_wc = R_z(θ + o) L gives dR_wc/dθ = K R_wc with
    K the generator of z rotations, so dp/dθ = (d K) R_wc = (d_y, −d_x, 0) R_wc."""
    dp = np.empty((len(p), 3, 3))  # [point, coordinate of p, parameter]
    dp[:, :, 0] = -R_wc[0]
    dp[:, :, 1] = -R_wc[1]
    dp[:, :, 2] = np.c_[d[:, 1], -d[:, 0], np.zeros(len(d))] @ R_wc
    z = p[:, 2:3]
    du = camera.fx / z * (dp[:, 0] - p[:, 0:1] / z * dp[:, 2])
    dv = camera.fy / z * (dp[:, 1] - p[:, 1:2] / z * dp[:, 2])
    return np.stack([du, dv], axis=1)


def refine(pose: np.ndarray, uv: np.ndarray, xyz: np.ndarray, offset_rad: np.ndarray,
           camera: Camera, height: float, scale_px: float | None) -> np.ndarray:
    """Pose minimising the reprojection error (soft-L1 with ``scale_px``; None: plain squares),
    with the analytic Jacobian (:func:`reprojection`): finite differences cost three more
    projections per step and were a third of the localize stage's time."""
    cache: dict = {}

    def evaluate(p):
        key = p.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = reprojection(p, uv, xyz, offset_rad, camera, height, jacobian=True)
        return cache[key]

    def fun(p):
        return evaluate(p)[0].ravel()

    def jac(p):
        return evaluate(p)[1].reshape(-1, 3)

    kw = {"loss": "soft_l1", "f_scale": scale_px} if scale_px else {}
    sol = least_squares(fun, np.asarray(pose, np.float64), jac=jac, x_scale=np.array([0.1, 0.1, 0.01]), **kw)
    return sol.x


def _pose_from_set(uv: np.ndarray, xyz: np.ndarray, offset_rad: np.ndarray, camera: Camera,
                   height: float) -> np.ndarray | None:
    """Least-squares pose of a consensus set (RANSAC's final fit).

    Start: every point with a valid range gives its horizontal offset q_i from the centre in
    the base frame; the 2-D rigid motion taking the q_i onto the points' x, y (weighted
    Procrustes, weights 1 / (dρ/dβ)² so that points near camera height hardly count) is
    θ = atan2(Σ w (q_i × p_i), Σ w (q_i · p_i)) on centred vectors, centre = p̄ − R(θ) q̄. Then
    least squares on the reprojection error of all points.
    """
    alpha, tan_beta = view_angles(uv, camera)
    dz = xyz[:, 2] - height
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = dz / tan_beta
        ok = np.isfinite(rho) & (rho > 0)
        w = np.where(ok, (np.abs(dz) / (rho ** 2 + dz ** 2)) ** 2, 0.0)
    if np.count_nonzero(ok) < 2:
        return None
    az = alpha + offset_rad
    q = np.c_[rho * np.cos(az), rho * np.sin(az)][ok]
    p, w = xyz[ok, :2], w[ok] / w[ok].sum()
    q_bar, p_bar = w @ q, w @ p
    qc, pc = q - q_bar, p - p_bar
    theta = np.arctan2(w @ (qc[:, 0] * pc[:, 1] - qc[:, 1] * pc[:, 0]), w @ np.einsum("ij,ij->i", qc, pc))
    ct, st = np.cos(theta), np.sin(theta)
    centre = p_bar - np.array([ct * q_bar[0] - st * q_bar[1], st * q_bar[0] + ct * q_bar[1]])
    return refine(np.array([centre[0], centre[1], theta]), uv, xyz, offset_rad, camera, height, None)


class _PlanarModel:
    """skimage RANSAC model; ``camera`` and ``height`` are set on a per-call subclass."""

    camera: Camera
    height: float

    def __init__(self, pose: np.ndarray):
        self.pose = pose

    @classmethod
    def from_estimate(cls, uv, xyz, offset_rad):
        if len(uv) == 2:
            pose = minimal_pose(uv, xyz, offset_rad, cls.camera, cls.height)
        else:  # final fit on the consensus set: least squares from a solvable pair
            pose = _pose_from_set(uv, xyz, offset_rad, cls.camera, cls.height)
        return cls(pose) if pose is not None else None

    def residuals(self, uv, xyz, offset_rad):
        r = reprojection(self.pose, uv, xyz, offset_rad, self.camera, self.height)
        return np.hypot(r[:, 0], r[:, 1])


def planar_pose(uv: np.ndarray, xyz: np.ndarray, image: np.ndarray, offsets_deg: np.ndarray,
                camera: Camera, height: float, max_error_px: float, max_trials: int,
                rng: np.random.Generator) -> PoseResult | None:
    """Level-camera pose at ``height`` from 2D-3D matches of a rig (module doc), or None.

    uv (n, 2) OpenCV pixels, xyz (n, 3), image (n,) index into offsets_deg (deg).
    """
    uv, xyz = np.asarray(uv, np.float64), np.asarray(xyz, np.float64)
    if len(uv) < 2:
        return None
    offset = np.radians(np.asarray(offsets_deg, np.float64))[np.asarray(image, np.int64)]
    # few matches (a region's k landmarks) have few distinct pairs: three draws per pair suffice
    max_trials = min(int(max_trials), 3 * len(uv) * (len(uv) - 1) // 2)
    model = type("PlanarModel", (_PlanarModel,), {"camera": camera, "height": float(height)})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "No inliers found": reported as None below
        best, inliers = ransac((uv, xyz, offset), model, min_samples=2, residual_threshold=max_error_px,
                               max_trials=max_trials, stop_probability=0.999, rng=rng)
    if best is None or inliers is None or best.pose is None:
        return None
    pose = refine(best.pose, uv[inliers], xyz[inliers], offset[inliers], camera, height, max_error_px)
    err = np.hypot(*reprojection(pose, uv, xyz, offset, camera, height).T)
    return level_pose(pose, height, err < max_error_px)


def level_pose(pose: np.ndarray, height: float, inliers: np.ndarray) -> PoseResult:
    """The :class:`PoseResult` of a level camera at (x, y, θ rad) and ``height``."""
    yaw = float(np.degrees(pose[2]) % 360.0)
    return PoseResult(np.array([pose[0], pose[1], height]), yaw, inliers, world_from_cam(yaw).T)
