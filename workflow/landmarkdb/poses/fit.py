"""Our pose estimate from pairwise motions: rotation fit, then translation fit, then metric frame.

From the pair hypotheses (a, b) with R^(ab) = cam_b_from_cam_a and unit t^(ab) (SPEC §3.2):
R_ab = (R^(ab))ᵀ feeds the rotation fit (``rotation_fit``), and the direction from c_a to c_b
in camera a, t_ab = −(R^(ab))ᵀ t^(ab), of the hypothesis the rotation fit kept, rotated into
the world by the fitted R_a, feeds the translation fit over pose nodes (``translation_fit``:
the images of one pose share one position). With ``distance_sigma_m`` > 0 the nominal distance
of every pair's poses enters the translation fit as a prior (σ = distance_sigma_m), so chains of
parallel directions (a forward drive) are fixed too; the pair weights, about 1 / (f² var θ),
become inverse variances in metres, f² w / d², for that system (a direction off by θ moves the
far centre by d θ). The result, in the frame of the first camera, is levelled with the cameras'
own up direction (nominal cameras are level: ``alignment.levelling_rotation``), then turned about
z, scaled and shifted onto the nominal x, y of poses.csv (``alignment.align_horizontal``), so z
is the height relative to the mean camera height and a sloped path stays sloped. The cameras'
residual tilt and the slope of the centres' plane are reported. An image is registered when both
its orientation and its pose's position are; every other image gets a reason (``reason``), and
with fewer than two positions (no frame to fit) nothing is registered.

Heading prior: the images of one pose see disjoint parts of the room when their headings differ
by more than the field of view, so image pairs alone often leave one rotation component per
heading. The nominal yaw of poses.csv links them: every two images of one pose get a prior pair
R_ab = R(yaw_a)ᵀ R(yaw_b) of level cameras (OpenCV camera axes, world z up), never dropped by
the robust loop, with weight 1 / (f σ_h)² (f focal length in pixels, σ_h = heading_sigma_deg in
radians). A pair with n inliers at σ px constrains its rotation to about σ / (f √n) rad, so its
weight ρ n / σ² is also about 1 / (f² var θ): both kinds of weight are inverse variances. With
σ_h of a degree the prior only matters where images give no link; the relative rotation of two
heading groups is then the average of the nominal offsets over all poses (with 1° of heading
jitter per image, about 1.4° / √poses). heading_sigma_deg = 0 disables the prior.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from .. import quaternion as quat
from ..camera import Camera, level_world_from_cam
from ..dataset import image_pose_index, unique_poses
from ..alignment import (align_horizontal, levelling_rotation, plane_tilt_deg, tilt_deg,
                        transform_poses)
from .rotation_fit import fit_rotations
from .translation_fit import fit_positions, world_directions


NO_ROTATION = "rotation: no pair links the image to the largest group of linked images"
NO_PAIR = "position: no image pair of this pose is kept by the rotation fit"
NOT_CONNECTED = "position: the pose's pairs do not reach the largest group of linked poses"
NOT_RIGID = ("position: directions alone do not fix the pose (parallel directions; set "
             "poses.translation.distance_sigma_m > 0 to use the nominal distances)")
OUTLIERS = "position: every pair of the pose disagrees with the fit (dropped as outliers)"
NO_FRAME = "position: fewer than two poses placed, no frame to fit"


@dataclass(frozen=True)
class RotationParams:
    """The rotation fit's parameters (config.yaml ``poses.rotation`` but the heading prior)."""

    max_residual_deg: float
    robust_rounds: int
    tol: float
    max_iterations: int


@dataclass(frozen=True)
class TranslationParams:
    """The translation fit's parameters (config.yaml ``poses.translation``)."""

    max_residual_deg: float
    robust_rounds: int
    parallel_deg: float
    distance_sigma_m: float  # 0: directions only (the thesis's fit)


@dataclass(frozen=True)
class FitParams:
    """Everything our fit reads from config.yaml's ``poses`` section."""

    heading_sigma_deg: float
    rotation: RotationParams
    translation: TranslationParams
    seed: int

    @classmethod
    def from_config(cls, rotation: dict, translation: dict, seed: int) -> FitParams:
        """From ``poses.rotation`` (with ``heading_sigma_deg``), ``poses.translation``, ``poses.seed``."""
        rot = dict(rotation)
        heading = rot.pop("heading_sigma_deg")
        return cls(heading, RotationParams(**rot), TranslationParams(**translation), seed)


@dataclass(frozen=True)
class PoseFit:
    """Per image: cam_from_world quaternion (w-first), centre, registered, and why an image is
    not registered (``reason``: None where registered); plus diagnostics."""

    q_cam_from_world: np.ndarray
    centres: np.ndarray
    registered: np.ndarray
    reason: np.ndarray
    diagnostics: dict


def heading_prior_pairs(pose_of_image: np.ndarray, yaw_deg: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (a < b) of images of one pose and its nominal R_ab (w-first quaternion)."""
    a, b = np.triu_indices(len(pose_of_image), k=1)
    same = pose_of_image[a] == pose_of_image[b]
    a, b = a[same], b[same]
    R = level_world_from_cam(yaw_deg)
    q_ab = quat.from_matrix(np.einsum("kji,kjl->kil", R[a], R[b]))  # R_aᵀ R_b
    return a, b, q_ab


def fit_poses(pose_of_image: np.ndarray, nominal_xy: np.ndarray, yaw_deg: np.ndarray,
              focal_px: float, hypotheses: dict[str, np.ndarray], *, heading_sigma_deg: float,
              rotation: RotationParams, translation: TranslationParams,
              rng: np.random.Generator) -> PoseFit:
    """Fit all image poses from the pair hypotheses with weight > 0 (plus the heading prior).

    pose_of_image (n,) pose index per image; nominal_xy (n_poses, 2) nominal positions (m);
    yaw_deg (n,) nominal headings; hypotheses: one row per motion hypothesis with keys a, b
    (images), pair (id shared by the hypotheses of one pair), homography (bool), q_b_from_a,
    t_b_from_a, weight (the pair's).
    """
    n = len(pose_of_image)
    n_poses = len(nominal_xy)
    h = hypotheses
    ok = (h["weight"] > 0) & np.all(np.isfinite(h["q_b_from_a"]), axis=1)
    a, b, w, pair = h["a"][ok], h["b"][ok], h["weight"][ok], h["pair"][ok]
    q_ab = quat.conjugate(h["q_b_from_a"][ok])  # R_ab = (R^(ab))ᵀ
    if heading_sigma_deg > 0:
        prior_a, prior_b, prior_q = heading_prior_pairs(pose_of_image, yaw_deg)
        prior_w = np.full(len(prior_a), (focal_px * np.radians(heading_sigma_deg)) ** -2)
    else:
        prior_a = prior_b = np.zeros(0, dtype=np.int64)
        prior_q, prior_w = np.zeros((0, 4)), np.zeros(0)
    fixed = np.r_[np.zeros(len(a), dtype=bool), np.ones(len(prior_a), dtype=bool)]
    rot = fit_rotations(n, np.r_[a, prior_a], np.r_[b, prior_b], np.r_[q_ab, prior_q],
                        np.r_[w, prior_w], max_residual_deg=rotation.max_residual_deg,
                        robust_rounds=rotation.robust_rounds, tol=rotation.tol,
                        max_iterations=rotation.max_iterations, fixed=fixed,
                        group=np.r_[pair, pair.max(initial=-1) + 1 + np.arange(len(prior_a))])
    R_ba = quat.to_matrix(h["q_b_from_a"][ok])
    t_cam_a = -np.einsum("kji,kj->ki", R_ba, h["t_b_from_a"][ok])  # −(R^(ab))ᵀ t^(ab)
    use = rot.kept[: len(a)]
    T = world_directions(rot.q_world_from_cam, a[use], t_cam_a[use])
    u, v = pose_of_image[a[use]], pose_of_image[b[use]]
    sigma_d = translation.distance_sigma_m
    prior = {}
    w_t = w[use]
    if sigma_d > 0:
        d = np.linalg.norm(nominal_xy[v] - nominal_xy[u], axis=1)
        d_floor = np.maximum(d, 0.01 * np.median(d)) if len(d) else d
        w_t = focal_px**2 * w_t / d_floor**2
        prior = {"prior_distance": d, "prior_weight": np.full(len(d), sigma_d**-2)}
    tra = fit_positions(n_poses, u, v, T, w_t,
                        max_residual_deg=translation.max_residual_deg,
                        robust_rounds=translation.robust_rounds,
                        parallel_deg=translation.parallel_deg, rng=rng, **prior)
    nodes = tra.registered
    registered = rot.registered & nodes[pose_of_image]
    q_cfw = quat.conjugate(rot.q_world_from_cam)
    centres = tra.positions[pose_of_image]
    s, frame = None, {}
    if registered.any() and nodes.sum() >= 2:
        q_cfw, centres, s, frame = level_and_place(q_cfw, centres, registered,
                                                    tra.positions[nodes], nominal_xy[nodes])
    else:
        registered[:] = False
    reason = _reasons(pose_of_image, rot.registered, tra, u, v, n_poses, registered,
                      sigma_d == 0)
    q_cfw[~registered] = np.nan
    centres[~registered] = np.nan
    diagnostics = {
        "pairs_used": int(len(np.unique(pair))),
        "hypotheses_used": int(ok.sum()),
        "pairs_kept_rotation": int(use.sum()),
        "homographies_kept_rotation": int(np.count_nonzero(use & h["homography"][ok])),
        "heading_prior_pairs": int(len(prior_a)),
        "pairs_kept_translation": int(tra.kept.sum()),
        "rotation_residual_deg_median": _nanmedian(rot.residual_deg[: len(a)][use]),
        "direction_residual_deg_median": _nanmedian(tra.residual_deg[tra.kept]),
        "rotation_iterations": rot.iterations,
        "singular_value_ratio": (tra.singular_ratio if np.isfinite(tra.singular_ratio)
                                 else None),
        "poses_registered": int(np.unique(pose_of_image[registered]).size),
        "poses_fixed_by_distance_prior": int(np.count_nonzero(nodes & ~tra.rigid)),
        "scale_m_per_unit": s,
        **frame,
        "unregistered_images": {r: int(np.count_nonzero(reason == r))
                                for r in sorted(set(reason[~registered].tolist()))},
        "unregistered_poses": np.unique(pose_of_image[~registered]).tolist(),
    }
    return PoseFit(q_cfw, centres, registered, reason, diagnostics)


def fit_dataset(poses: pa.Table, camera: Camera, hypotheses: dict[str, np.ndarray],
                params: FitParams) -> PoseFit:
    """Our fit of the images of ``poses`` (poses.csv order) from their pair hypotheses
    (``motion.PairEstimates.hypotheses``): the poses stage's step after the pairs."""
    up = unique_poses(poses)
    return fit_poses(image_pose_index(poses), np.c_[up["x"], up["y"]], np.asarray(poses.column("yaw_deg")),
                     camera.fx, hypotheses, heading_sigma_deg=params.heading_sigma_deg,
                     rotation=params.rotation, translation=params.translation,
                     rng=np.random.default_rng(params.seed))


def level_and_place(q_cfw: np.ndarray, centres: np.ndarray, registered: np.ndarray,
                     node_positions: np.ndarray, node_nominal_xy: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, float, dict]:
    """Our frame for fitted poses: level with the registered cameras' up, then turn about z,
    scale and shift the pose positions ``node_positions`` onto ``node_nominal_xy``. Returns the
    moved poses, the scale, and the cameras' tilt after levelling and the slope of the
    positions' plane (degrees)."""
    L = levelling_rotation(quat.to_matrix(quat.conjugate(q_cfw[registered])))
    q_cfw, centres = transform_poses(q_cfw, centres, 1.0, L, np.zeros(3))
    s, R, t = align_horizontal(node_positions @ L.T, node_nominal_xy)
    q_cfw, centres = transform_poses(q_cfw, centres, s, R, t)
    tilt = tilt_deg(quat.to_matrix(quat.conjugate(q_cfw[registered])))
    frame = {"camera_tilt_deg_median": float(np.median(tilt)),
             "camera_tilt_deg_max": float(tilt.max()),
             "path_plane_tilt_deg": plane_tilt_deg(s * node_positions @ L.T)}
    return q_cfw, centres, s, frame


def _reasons(pose_of_image: np.ndarray, rotation_registered: np.ndarray, tra, u: np.ndarray,
             v: np.ndarray, n_poses: int, registered: np.ndarray, no_prior: bool) -> np.ndarray:
    """Per image, why it is not registered (the first step that failed), None where it is."""
    has_pair = np.zeros(n_poses, dtype=bool)
    has_pair[u] = has_pair[v] = True
    pose = pose_of_image
    reason = np.full(len(pose), NO_FRAME, dtype=object)
    reason[~tra.registered[pose] & tra.connected[pose]] = NOT_RIGID if no_prior else OUTLIERS
    reason[~tra.connected[pose]] = NOT_CONNECTED
    reason[~has_pair[pose]] = NO_PAIR
    reason[~rotation_registered] = NO_ROTATION
    reason[registered] = None
    return reason


def _nanmedian(x: np.ndarray) -> float | None:
    return float(np.median(x)) if len(x) else None
