"""Smooth random robot paths over the free floor, and their odometry.

The robot follows random waypoints with pure pursuit: each frame it turns towards the current
waypoint by at most ``max_turn_deg`` and moves forward by a step between ``step_min_m`` and
``step_max_m`` (long on straight stretches, short in sharp turns, so the path is smooth and its
tightest turning radius is ``step_min_m / max_turn``). Waypoints lie at least
``waypoint_clearance_m`` inside the free floor, more than that turning radius, so the robot can
always turn back towards the next one. Before each step it checks the arc of ``lookahead_m`` of
every candidate turn rate and takes the free one closest to the wanted turn; if no arc is free
(rare: a waypoint passed close to the edge) it turns on the spot by ``max_turn_deg``, the only
frames with a step below ``step_min_m``. A waypoint inside one of the two tightest turning
circles (pure pursuit would orbit it) or not reached within ``patience`` frames is replaced. One seeded generator draws everything.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .floor import FreeFloor
from .geometry import compose, relative
from .motion import OdometryNoise


@dataclass(frozen=True)
class PathParams:
    """Shape of a random path (frames, metres, degrees)."""

    frames: int
    step_min_m: float = 0.10
    step_max_m: float = 0.20
    max_turn_deg: float = 10.0
    lookahead_m: float = 1.2
    waypoint_clearance_m: float = 0.7
    waypoint_radius_m: float = 0.3
    patience: int = 60


def _arc_step(turn: np.ndarray, step: float) -> np.ndarray:
    """Increment (..., 3) of one step of ``step`` metres turning by ``turn`` (chord of the arc)."""
    return np.stack([step * np.cos(turn / 2), step * np.sin(turn / 2), turn], axis=-1)


def _free_steps(floor: FreeFloor, pose: np.ndarray, turns: np.ndarray, step: float, length: float
                ) -> tuple[np.ndarray, int]:
    """For each constant turn rate, how many steps from ``pose`` stay on the free floor, out of the
    steps covering ``length`` m (all candidates advanced together, one step at a time)."""
    n = max(1, int(np.ceil(length / step)))
    p = np.broadcast_to(pose, (len(turns), 3))
    alive, count = np.ones(len(turns), bool), np.zeros(len(turns), int)
    for _ in range(n):
        p = compose(p, _arc_step(turns, step))
        alive &= floor.is_free(p[:, :2])
        count += alive
    return count, n


def random_path(floor: FreeFloor, params: PathParams, rng: np.random.Generator) -> np.ndarray:
    """Poses (frames, 3) of one smooth random path on the free floor."""
    max_turn = np.radians(params.max_turn_deg)
    turns = np.linspace(-max_turn, max_turn, 21)

    def waypoint():
        return floor.sample_poses(rng, 1, params.waypoint_clearance_m)[0]

    radius = params.step_min_m / (2 * np.sin(max_turn / 2))  # tightest turning circle

    def unreachable(to_goal):
        """The goal lies inside one of the two tightest turning circles: pursuit would orbit it."""
        return min(np.hypot(to_goal[0], to_goal[1] - radius), np.hypot(to_goal[0], to_goal[1] + radius)) < radius

    pose = waypoint()
    goal, since = waypoint()[:2], 0
    out = [pose]
    for _ in range(params.frames - 1):
        to_goal = relative(pose, np.r_[goal, 0.0])
        while (np.hypot(*to_goal[:2]) < params.waypoint_radius_m or since > params.patience
               or unreachable(to_goal)):
            goal, since = waypoint()[:2], 0
            to_goal = relative(pose, np.r_[goal, 0.0])
        want = float(np.clip(np.arctan2(to_goal[1], to_goal[0]), -max_turn, max_turn))
        step = params.step_max_m - (params.step_max_m - params.step_min_m) * abs(want) / max_turn
        step = float(np.clip(step * rng.uniform(0.9, 1.1), params.step_min_m, params.step_max_m))
        free, n = _free_steps(floor, pose, turns, step, params.lookahead_m)
        if free[np.argmin(np.abs(turns - want))] < n:  # the wanted turn is blocked: slow down
            step = params.step_min_m
            free, n = _free_steps(floor, pose, turns, step, params.lookahead_m)
        if free.max() < n:  # cornered: turn on the spot towards the side with most free floor
            step = 0.0
        cand = turns[free == free.max()]
        turn = cand[np.argmin(np.abs(cand - want))] if step else turns[[0, -1]][np.argmax(free[[0, -1]])]
        pose = compose(pose, _arc_step(turn, step))
        since += 1
        out.append(pose)
    return np.array(out)


def noisy_odometry(poses: np.ndarray, noise: OdometryNoise, rng: np.random.Generator) -> np.ndarray:
    """Odometry (frames - 1, 3): the true increments between consecutive poses plus drawn errors."""
    return noise.sample(relative(poses[:-1], poses[1:]), rng)
