"""Snakemake script of checkpoint poses_colmap_database: the image-graph components that the
COLMAP cross-check reconstructs one by one (colmap/components.json, image names per component)
and for each a database of our keypoints and matches (colmap/databases/<component>.db)."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_text
from landmarkdb.poses.colmap import write_component_databases
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.logs import log
from landmarkdb.poses.tables import keypoint_xy, read_pairs


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params
    snap = snakemake.config["pose_graph"]["snap_spacing"]  # only the image names are used here
    names = read_poses(inp.poses, snap).column("image").to_pylist()
    camera = read_camera(inp.camera)
    xy = keypoint_xy(read_parquet(inp.features, columns=["image", "keypoint", "x", "y"]), names,
                     inp.features)
    pairs = read_pairs(read_parquet(inp.pairs), names, inp.pairs)
    components, summary = write_component_databases(
        out.databases, camera, names, xy, pairs["pair_a"], pairs["pair_b"], pairs["matches"],
        min_num_inliers=par.colmap["min_num_inliers"], max_error_px=par.colmap["max_error_px"],
        seed=par.seed)
    log.info("%s", summary)
    write_text(out.components, json.dumps(
        {"components": [[names[i] for i in c] for c in components],
         "images_in_no_component": summary["images_in_no_component"]}, indent=1) + "\n")
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
