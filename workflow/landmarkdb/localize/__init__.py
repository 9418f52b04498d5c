"""Localization in landmark databases (SPEC §4): pure functions, no I/O.

* ``database``: :class:`LandmarkDatabase` (3-D points, descriptors, optional :class:`Regions`
  with model views and the overlap graph); builders :func:`region_database` (ours, from a
  setting's landmarks and regions tables), :func:`full_database` (every class with a 3-D point),
  :func:`subset` (the same-budget baselines), :func:`visibility_rows`, :func:`image_poses`.
* ``selection``: the same-budget baselines, exactly N points each: :func:`k_cover`,
  :func:`random_subset`, :func:`summarization_ilp`.
* ``matching``: query → database descriptors, OpenCV 2-NN + ratio test, one match per point.
* ``planar``: level camera (or rig) at known height, 2-point minimal solver in skimage RANSAC,
  reprojection refinement: :func:`planar_pose`.
* ``pnp``: 6-DoF pose with pycolmap, generalized over a query's rig: :func:`absolute_pose`.
* ``localizer``: :class:`LocalizeParams`, :class:`Query`, :class:`Prior`, :class:`Estimate`;
  :func:`localize_regions` (the thesis's region localizer: voting, neighbourhood hypotheses
  scored on every match, on-line mode from a prior), :func:`localize_full` (flat, optionally
  with a prior radius), :func:`nearest_pose`.
* ``runs``: the methods of one localize job composed (:func:`~.runs.run_full`,
  :func:`~.runs.run_setting` with typed :class:`~.runs.RunParams`); ``metrics``: the stage's
  metrics fragment (:func:`~.metrics.localization_metrics`).
"""

from .database import (ImagePoses, LandmarkDatabase, ModelView, Regions, Seen, full_database, image_poses,
                       make_regions, region_database, subset, visibility_rows, with_seen)
from .localizer import (Estimate, LocalizeParams, Prior, Query, localize_full, localize_regions,
                        nearest_pose)
from .matching import Matches, match
from .planar import planar_pose
from .pnp import PoseResult, absolute_pose
from .selection import k_cover, random_subset, summarization_ilp

__all__ = [
    "Estimate", "ImagePoses", "LandmarkDatabase", "LocalizeParams", "Matches", "ModelView", "PoseResult",
    "Prior", "Query", "Regions", "Seen", "absolute_pose", "full_database", "image_poses", "k_cover",
    "localize_full", "localize_regions", "make_regions", "match", "nearest_pose", "planar_pose",
    "random_subset", "region_database", "subset", "summarization_ilp", "visibility_rows", "with_seen",
]
