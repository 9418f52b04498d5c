"""Snakemake script of rule render_trajectory: one trajectory of a preset, in the trajectory format."""


import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import write_text
from landmarkdb.localize.queries import nearest_cells
from landmarkdb.logs import log
from landmarkdb.dataset import POSES_CSV_SCHEMA
from landmarkdb.render.synthesize import render_views
from landmarkdb.tracking import random_path, noisy_odometry
from landmarkdb.tracking.recording import frames_csv, images_csv, render_plan, rig_yaml
from landmarkdb.tracking.settings import TrackingSettings, path_params, preset_floor

import pyarrow as pa


def main(snakemake):
    out, par = snakemake.output, snakemake.params
    cfg, preset = par.tracking, par.preset
    settings = TrackingSettings.from_config(cfg)
    plan = cfg["trajectories"][snakemake.wildcards.dataset]
    index = list(plan["frames"]).index(snakemake.wildcards.trajectory)
    rng = np.random.default_rng([settings.seed, 16, index])
    floor = preset_floor(preset, cfg["floor"], plan["margin_m"])
    truth = random_path(floor, path_params(cfg, par.frames), rng)
    odometry = noisy_odometry(truth, settings.noise, rng)
    offsets = [float(h) for h in preset["headings_deg"]]
    height = float(preset["camera"]["height_m"])
    images, cameras = render_plan(truth, offsets, height, preset["jitter"],
                                  float(preset["exposure"]["gain_sigma"]), rng)
    cells = nearest_cells(preset, truth[:, :2])
    frame = np.asarray(images.column("frame"))
    cam = np.asarray(images.column("camera"))
    poses = pa.table({
        "image": images.column("image"), "pose": images.column("frame"),
        "grid_i": pa.array(cells[frame, 0].astype(np.int32)), "grid_j": pa.array(cells[frame, 1].astype(np.int32)),
        "x": pa.array(truth[frame, 0]), "y": pa.array(truth[frame, 1]),
        "yaw_deg": pa.array((np.degrees(truth[frame, 2]) + np.asarray(offsets)[cam]) % 360.0),
    }, schema=POSES_CSV_SCHEMA)
    render_views(preset, poses, cameras, out.images, out.poses, out.camera, out.cameras,
                 noise_seed=(settings.seed, 16 + index), threads=snakemake.threads,
                 params={"preset": preset, "tracking": cfg, "trajectory": snakemake.wildcards.trajectory})
    write_text(out.frames, frames_csv(truth, odometry))
    write_text(out.image_list, images_csv(images))
    write_text(out.rig, rig_yaml(height, offsets))
    steps = np.hypot(*np.diff(truth[:, :2], axis=0).T)
    log.info("%d frames, %.1f m, steps %.3f..%.3f m", len(truth), steps.sum(), steps.min(), steps.max())


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
