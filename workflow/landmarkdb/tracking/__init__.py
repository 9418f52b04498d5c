"""Tracking a moving robot with a landmark database (seeds 001 and 002, SPEC §6).

Pure functions and small stateful filters on arrays; no I/O except ``recording``'s readers.

* ``geometry``: planar poses (x, y, yaw), :func:`compose`, :func:`relative`, the camera
  :class:`Rig` and the vectorised :func:`project` (every match under every particle).
* ``floor``: :class:`FreeFloor`, where the robot may be (paths, uniform starts, kidnappings).
* ``trajectory``: :func:`random_path` (smooth random paths, :class:`PathParams`) and
  :func:`noisy_odometry`; ``motion``: the odometry noise model :class:`OdometryNoise` and
  :func:`dead_reckoning`.
* ``recording``: the trajectory folder format (``data/<d>/trajectories/<name>/``) and
  :func:`read_recording`.
* ``observation``: a frame's matches (:class:`Observation`) and the robust reprojection
  likelihood; ``frames``: matching a frame against a :class:`landmarkdb.localize.LandmarkDatabase`
  and the pair hypotheses of the dual proposal.
* ``mcl``: sigma-MCL (:class:`MCL`, :class:`MCLParams`): motion and dual proposals mixed by phi,
  one importance weight per sample, systematic resampling. ``switching``: region switching for
  MCL (:class:`~.switching.SwitchParams`, :class:`~.switching.RegionSearch`). ``ekf``: EKF with a
  known map (:class:`EKFParams`), active or all, relocalized from a single-frame fix.
* ``databases``: the database a tracking job names (full, a region setting, a same-size baseline).
* ``protocol``: unknown start, kidnapping as a splice of the recording (:func:`kidnap_sequence`),
  per-frame errors and :func:`summarize`; ``run``: matching every frame once
  (:func:`~.run.match_frames`) and the trackers over a sequence (:func:`~.run.run_trackers`,
  :func:`~.run.track_recording`: the entry point for a recording, e.g. a real sequence).
* ``plan``: a preset trajectory's path, odometry and render plan (:func:`~.plan.plan_trajectory`).
* ``settings``: the ``tracking`` config section as typed parameters.
"""

from .ekf import EKFParams
from .floor import FreeFloor
from .geometry import Rig, compose, project, relative, wrap
from .mcl import MCL, MCLParams, systematic_resample
from .motion import OdometryNoise, dead_reckoning
from .observation import LikelihoodParams, Observation, log_likelihood
from .protocol import FrameScores, ProtocolParams, Sequence, errors, kidnap_sequence, summarize
from .trajectory import PathParams, noisy_odometry, random_path

__all__ = [
    "EKFParams", "FrameScores", "FreeFloor", "LikelihoodParams", "MCL", "MCLParams", "Observation", "OdometryNoise",
    "PathParams", "ProtocolParams", "Rig", "Sequence", "compose", "dead_reckoning", "errors",
    "kidnap_sequence", "log_likelihood", "noisy_odometry", "project", "random_path", "relative",
    "summarize", "systematic_resample", "wrap",
]
