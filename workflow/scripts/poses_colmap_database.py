"""Snakemake script of checkpoint poses_colmap_database: the image-graph components that the
COLMAP cross-check reconstructs one by one (colmap/components.json, image names per component)
and for each a database of our keypoints and matches (colmap/databases/<component>.db)."""

import json
from pathlib import Path

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_text
from landmarkdb.poses.colmap import component_pairs, image_components, write_database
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
    a, b, matches = pairs["pair_a"], pairs["pair_b"], pairs["matches"]
    components = image_components(len(names), a, b, matches,
                                  min_num_inliers=par.colmap["min_num_inliers"])
    Path(out.databases).mkdir(parents=True, exist_ok=True)
    per_component = []
    for k, members in enumerate(components):
        ka, kb, km = component_pairs(members, a, b, matches)
        per_component.append(write_database(
            Path(out.databases) / f"{k}.db", camera, [names[i] for i in members],
            [xy[i] for i in members], ka, kb, km, min_num_inliers=par.colmap["min_num_inliers"],
            max_error_px=par.colmap["max_error_px"], seed=par.seed) | {"images": len(members)})
    in_none = len(names) - sum(map(len, components))
    summary = {"verified_pairs": sum(c["verified_pairs"] for c in per_component),
               "verify_seconds": sum(c["verify_seconds"] for c in per_component),
               "images_in_no_component": in_none, "components": per_component}
    log.info("%s", summary)
    write_text(out.components, json.dumps(
        {"components": [[names[i] for i in c] for c in components],
         "images_in_no_component": in_none}, indent=1) + "\n")
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
