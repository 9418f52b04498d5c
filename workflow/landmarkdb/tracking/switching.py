"""Region switching (SPEC §4.1-4.2) for sigma-MCL: match only the landmarks of the regions the
particle cloud is in, and their neighbours in the overlap graph.

The thesis's robot knows its region and tracks that region's k landmarks; when it leaves the
region it switches to an overlapping one, and when it does not know its region (start-up,
kidnapping) it falls back to global voting. Here the particle cloud says where the robot is:

* **Local mode.** The cloud is *concentrated* — at least ``concentrated_share`` of the particles
  lie within the estimate radii of the estimate — and the last estimate explained at least
  ``min_explained`` of its frame's matches (reprojection error within ``max_error_px``). The
  frame is matched only against the landmarks of the regions holding the cloud's core (the
  particles near the estimate: their nearest covered node, for view-level nodes the views facing
  each used camera's heading) and their overlapping neighbours (:attr:`Regions.local`), so a
  robot crossing into a neighbour region already has its landmarks. The robot knows where it is,
  so no global hypotheses are drawn: the motion proposal alone (phi = 1).
* **Global mode** (the first frame, a spread cloud, or a local frame that the estimate no longer
  explains: the robot left the searched regions or was carried away): the frame is matched
  against the whole database and the full sigma-MCL step (motion and dual proposals) runs.

The per-frame cost is what the switch saves: fewer descriptors searched (matching), fewer
matches to score under every particle, no pair hypotheses while tracking.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..localize import LandmarkDatabase
from .frames import observe
from .geometry import Rig, project, wrap
from .observation import Observation


@dataclass(frozen=True)
class SwitchParams:
    """When the cloud counts as located (share of particles near the estimate, matches explained)."""

    concentrated_share: float = 0.8
    min_explained: int = 3
    max_error_px: float = 15.0


class RegionSearch:
    """Which landmarks a located cloud searches in a region database (module doc)."""

    def __init__(self, db: LandmarkDatabase):
        if db.regions is None:
            raise ValueError(f"database {db.name!r} has no region structure: region switching needs regions")
        self.db = db
        reg = db.regions
        rows = np.concatenate(reg.nodes) if len(reg) else np.zeros(0, np.int64)
        cols = np.repeat(np.arange(len(reg)), [len(n) for n in reg.nodes])
        self._node_regions = sp.csr_array((np.ones(len(rows), bool), (rows, cols)),
                                          shape=(len(reg.node_pose), len(reg)))
        covered = np.flatnonzero(np.diff(self._node_regions.indptr) > 0)
        xy, at = np.unique(reg.node_xy[covered], axis=0, return_inverse=True)
        self._positions = cKDTree(xy) if len(xy) else None
        self._nodes_at = [covered[at.ravel() == i] for i in range(len(xy))]
        self._views = bool(len(covered)) and bool(np.isfinite(reg.node_yaw[covered]).all())
        self._rows: dict[bytes, np.ndarray] = {}

    def regions(self, core: np.ndarray, cam_yaw_deg: np.ndarray) -> np.ndarray:
        """Regions holding the poses ``core`` (n, 3): each pose's nearest covered node position,
        and there every node (pose nodes) or the views within 45° of a camera heading
        (``cam_yaw_deg``: the used cameras' offsets from the robot's heading)."""
        if self._positions is None or not len(core):
            return np.zeros(0, np.int64)
        _, at = self._positions.query(core[:, :2])
        nodes = []
        for p in np.unique(at):
            n = self._nodes_at[p]
            if self._views:
                yaws = np.degrees(core[at == p, 2])[:, None] + np.asarray(cam_yaw_deg)[None, :]
                gap = np.abs(wrap(np.radians(self.db.regions.node_yaw[n][:, None] - yaws.ravel()[None, :])))
                n = n[(gap <= np.radians(45.0)).any(axis=1)]
            nodes.append(n)
        nodes = np.unique(np.concatenate(nodes))
        inc = self._node_regions
        return np.unique(np.concatenate([inc.indices[inc.indptr[n]:inc.indptr[n + 1]] for n in nodes]
                                        + [np.zeros(0, np.int64)])).astype(np.int64)

    def descriptor_rows(self, regions: np.ndarray) -> np.ndarray:
        """Descriptor rows of the landmarks of ``regions`` and their neighbours (cached per set)."""
        key = np.asarray(regions, np.int64).tobytes()
        rows = self._rows.get(key)
        if rows is None:
            reg = self.db.regions
            points = np.unique(np.concatenate([reg.local[r] for r in regions] + [np.zeros(0, np.int64)]))
            rows = self._rows[key] = np.flatnonzero(np.isin(self.db.descriptor_point, points))
        return rows

    def observe(self, keypoints: list[np.ndarray], descriptors: list[np.ndarray], cams: list[int],
                ratio: float, rows: np.ndarray | None) -> Observation:
        """The frame's matches to the descriptors ``rows`` (None: the whole database)."""
        return observe(self.db, keypoints, descriptors, cams, ratio, rows)


def explained(rig: Rig, pose: np.ndarray, obs: Observation, max_error_px: float) -> int:
    """Matches of ``obs`` that reproject within ``max_error_px`` at ``pose`` (in front of the camera)."""
    if len(obs) == 0:
        return 0
    uv, depth = project(rig, pose[None], obs.cams, obs.points)
    err = np.where(depth[0] > 0, np.hypot(*(uv[0] - obs.uv).T), np.inf)
    return int(np.count_nonzero(err <= max_error_px))


def concentrated_share(particles: np.ndarray, estimate: np.ndarray, radius_m: float, radius_rad: float
                       ) -> tuple[float, np.ndarray]:
    """(share of particles within the radii of ``estimate``, those particles)."""
    near = (np.hypot(*(particles[:, :2] - estimate[:2]).T) <= radius_m) \
        & (np.abs(wrap(particles[:, 2] - estimate[2])) <= radius_rad)
    return float(near.mean()), particles[near]
