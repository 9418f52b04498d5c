"""Snakemake script of rule render_trajectory: one trajectory of a preset, in the trajectory format
(planned by ``tracking.plan``)."""

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import write_text
from landmarkdb.logs import log
from landmarkdb.render.synthesize import render_views
from landmarkdb.tracking.plan import plan_trajectory
from landmarkdb.tracking.recording import frames_csv, images_csv, rig_yaml


def main(snakemake):
    out, par = snakemake.output, snakemake.params
    cfg, preset = par.tracking, par.preset
    plan = cfg["trajectories"][snakemake.wildcards.dataset]
    index = list(plan["frames"]).index(snakemake.wildcards.trajectory)
    traj = plan_trajectory(preset, cfg, index, par.frames, plan["margin_m"])
    render_views(preset, traj.poses, traj.cameras, out.images, out.poses, out.camera, out.cameras,
                 noise_seed=(int(cfg["seed"]), 16 + index), threads=snakemake.threads,
                 params={"preset": preset, "tracking": cfg, "trajectory": snakemake.wildcards.trajectory})
    write_text(out.frames, frames_csv(traj.truth, traj.odometry))
    write_text(out.image_list, images_csv(traj.images))
    write_text(out.rig, rig_yaml(traj.height_m, traj.offsets_deg))
    steps = np.hypot(*np.diff(traj.truth[:, :2], axis=0).T)
    log.info("%d frames, %.1f m, steps %.3f..%.3f m", len(traj.truth), steps.sum(), steps.min(), steps.max())


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
