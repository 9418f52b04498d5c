"""Bundle adjustment of our fitted poses on the pairs' own correspondences (``ours_refined``).

The thesis's fit (``pose_fit``) averages pairwise rotations and directions; it never looks at
the image points again, so its positions stay 3-8x less accurate than COLMAP's on the same
matches. This step hands the fitted poses and the inlier correspondences of the estimated pairs
to COLMAP's machinery and lets it do what a bundle adjustment does best:

1. a ``pycolmap.Reconstruction`` with our camera (PINHOLE, intrinsics held fixed; +0.5 px to
   COLMAP's pixel convention), every registered image at its fitted pose and all its keypoints;
2. a ``pycolmap.CorrespondenceGraph`` of the pairs' essential-matrix inliers, from which COLMAP's
   ``IncrementalTriangulator`` builds the tracks (its own union of matches across images),
   triangulates them at the fitted poses and merges and completes them;
3. ``rounds`` times: complete and merge tracks, ``pycolmap.bundle_adjustment`` of poses and
   points (robust Cauchy loss), then COLMAP's filter of points reprojecting worse than
   ``max_reprojection_px`` or seen under too small an angle;
4. the gauge: every centre has a prior at our fitted one (``position_sigma``), and the result
   is levelled with the cameras' up and fitted onto the nominal x, y exactly as our fit is
   (``pose_fit.level_and_place``), so it can replace ours in every later stage.

Images our fit did not register stay unregistered (with its reason); a registered image that
ends up observing no 3-D point keeps its fitted pose (it is still registered, but not refined).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pycolmap

from .. import quaternion as quat
from ..camera import Camera
from ..dataset import image_pose_index, unique_poses
from .fit import level_and_place
from ..pose_graph import median_spacing


@dataclass(frozen=True)
class RefineParams:
    """rounds: adjust-filter rounds; position_sigma: std. dev. of the prior tying each centre to
    our fitted one, in median neighbour spacings of the nominal poses; max_reprojection_px:
    observations reprojecting worse are dropped after each round; loss_scale_px: scale of the
    Cauchy loss; min_angle_deg: smallest triangulation angle of a point; max_iterations: Ceres
    iterations per adjustment."""

    rounds: int = 1
    position_sigma: float = 0.04
    max_reprojection_px: float = 2.0
    loss_scale_px: float = 1.0
    min_angle_deg: float = 1.5
    max_iterations: int = 10


@dataclass(frozen=True)
class Refined:
    """Refined cam_from_world (w-first) and centres in the fit's own frame (NaN where not
    registered), which images observe a 3-D point, and the adjustment's statistics."""

    q_cam_from_world: np.ndarray
    centres: np.ndarray
    refined: np.ndarray
    diagnostics: dict


def refine_dataset(poses: pa.Table, camera: Camera, q_cam_from_world: np.ndarray, centres: np.ndarray,
                   registered: np.ndarray, keypoints: list[np.ndarray], pair_a: np.ndarray,
                   pair_b: np.ndarray, inliers: list[np.ndarray], params: RefineParams) -> Refined:
    """:func:`refine_poses` of our fit of the images of ``poses`` (poses.csv order): the poses
    stage's step after the fit."""
    up = unique_poses(poses)
    return refine_poses(q_cam_from_world, centres, registered, image_pose_index(poses),
                        np.c_[up["x"], up["y"]], camera.K, camera.width, camera.height, keypoints,
                        pair_a, pair_b, inliers, params)


def refine_poses(q_cam_from_world: np.ndarray, centres: np.ndarray, registered: np.ndarray,
                 pose_of_image: np.ndarray, nominal_xy: np.ndarray, K: np.ndarray, width: int,
                 height: int, keypoints: list[np.ndarray], pair_a: np.ndarray,
                 pair_b: np.ndarray, inliers: list[np.ndarray], params: RefineParams,
                 threads: int = 1) -> Refined:
    """Bundle-adjust the registered images' poses with the points of their correspondences.

    q_cam_from_world, centres, registered: our fit (nominal frame); pose_of_image (n,) and
    nominal_xy (n_poses, 2) as for ``pose_fit.fit_poses``; keypoints: per image (N_i, 2) pixel
    positions (OpenCV convention); pair_a, pair_b: image indices of each pair; inliers: per pair
    (m, 2) keypoint indices of its inlier matches. Each image's centre is tied to our fitted
    one by a prior of ``position_sigma`` spacings: it fixes the gauge of every part that shares
    no point with the rest (the headings of one pose on ``room`` see disjoint walls), and scales
    with the capture (castle-P19, 6 m apart: 1 cm held our 13 cm errors in place, 25 cm let
    the adjustment halve them). The images
    of one pose share one position afterwards, as in our fit (the mean of their centres).
    """
    n = len(registered)
    rec = pycolmap.Reconstruction()
    camera = pycolmap.Camera(model="PINHOLE", width=int(width), height=int(height),
                             params=[K[0, 0], K[1, 1], K[0, 2] + 0.5, K[1, 2] + 0.5],
                             camera_id=1)
    rec.add_camera_with_trivial_rig(camera)
    graph = pycolmap.CorrespondenceGraph()
    ids = np.flatnonzero(registered)
    for i in ids.tolist():
        xy = np.nan_to_num(np.asarray(keypoints[i], dtype=np.float64), nan=-1e6) + 0.5
        image = pycolmap.Image(name=str(i), keypoints=xy, camera_id=1, image_id=i + 1)
        R = quat.to_matrix(q_cam_from_world[i])
        pose = pycolmap.Rigid3d(pycolmap.Rotation3d(R), -R @ centres[i])
        rec.add_image_with_trivial_frame(image, pose)
        graph.add_image(i + 1, len(xy))
    pairs = 0
    for a, b, m in zip(np.asarray(pair_a).tolist(), np.asarray(pair_b).tolist(), inliers):
        if registered[a] and registered[b] and len(m):
            tvg = pycolmap.TwoViewGeometry()
            tvg.config = pycolmap.TwoViewGeometryConfiguration.CALIBRATED
            tvg.inlier_matches = np.ascontiguousarray(m, dtype=np.uint32)
            graph.add_two_view_geometry(a + 1, b + 1, tvg)
            pairs += 1
    graph.finalize()
    tri_opts = pycolmap.IncrementalTriangulatorOptions()
    tri_opts.min_angle = params.min_angle_deg
    tri_opts.random_seed = 0
    observations = pycolmap.ObservationManager(rec, graph)
    triangulator = pycolmap.IncrementalTriangulator(graph, rec, observations)
    for i in ids.tolist():
        triangulator.triangulate_image(tri_opts, i + 1)
    triangulated = rec.num_points3D()
    ba = pycolmap.BundleAdjustmentOptions()
    ba.refine_focal_length = ba.refine_principal_point = ba.refine_extra_params = False
    ba.print_summary = False
    ba.ceres.loss_function_type = pycolmap.LossFunctionType.CAUCHY
    ba.ceres.loss_function_scale = params.loss_scale_px
    ba.ceres.solver_options.max_num_iterations = params.max_iterations
    ba.ceres.solver_options.num_threads = threads
    prior_opts = pycolmap.PosePriorBundleAdjustmentOptions()
    prior_opts.alignment_ransac.max_error = 0.0  # already in the priors' frame: no alignment
    spacing = median_spacing(nominal_xy)
    sigma_m = params.position_sigma * (spacing if np.isfinite(spacing) else 1.0)
    cov = np.eye(3) * sigma_m**2
    priors = [pycolmap.PosePrior(corr_data_id=rec.image(i + 1).data_id, position=centres[i],
                                 position_covariance=cov,
                                 coordinate_system=pycolmap.PosePriorCoordinateSystem.CARTESIAN)
              for i in ids.tolist()]
    reports = []
    for _ in range(params.rounds):
        triangulator.complete_all_tracks(tri_opts)
        triangulator.merge_all_tracks(tri_opts)
        config = pycolmap.BundleAdjustmentConfig()
        for image_id in rec.reg_image_ids():
            config.add_image(image_id)
        config.set_constant_cam_intrinsics(1)
        adjuster = pycolmap.create_pose_prior_bundle_adjuster(ba, prior_opts, config, priors, rec)
        reports.append(adjuster.solve().brief_report())
        observations.filter_all_points3D(params.max_reprojection_px, params.min_angle_deg)
    q, c = np.full((n, 4), np.nan), np.full((n, 3), np.nan)
    q[registered], c[registered] = q_cam_from_world[registered], centres[registered]
    refined = np.zeros(n, dtype=bool)
    seen = {img for p in rec.points3D.values() for img in (e.image_id for e in p.track.elements)}
    for image_id in seen:
        img = rec.image(image_id)
        cfw = img.cam_from_world()
        q[image_id - 1] = np.roll(cfw.rotation.quat, 1)  # xyzw -> wxyz
        c[image_id - 1] = img.projection_center()
        refined[image_id - 1] = True
    poses = np.unique(pose_of_image[refined])
    pose_c = np.array([c[refined & (pose_of_image == p)].mean(axis=0) for p in poses.tolist()])
    if len(poses) >= 2:
        at = np.searchsorted(poses, pose_of_image)
        c[refined] = pose_c[at[refined]]
        q, c, _, frame = level_and_place(q, c, registered, pose_c, nominal_xy[poses])
    else:
        frame = {}
    diagnostics = {"pairs": pairs, "points_triangulated": int(triangulated),
                   "points3D": int(rec.num_points3D()),
                   "observations": int(rec.compute_num_observations()),
                   "mean_track_length": float(rec.compute_mean_track_length()),
                   "reprojection_px": float(rec.compute_mean_reprojection_error()),
                   "ceres": reports,
                   "images_refined": int(refined.sum()),
                   "images_not_refined": int(np.count_nonzero(registered & ~refined)), **frame}
    return Refined(q, c, refined, diagnostics)
