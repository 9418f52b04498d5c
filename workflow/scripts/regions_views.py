"""Snakemake script of rule decompose_views: a dataset's views (database images) for one setting."""

import json


from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.classes.tables import CLASSES_SCHEMA, VISIBILITY_SCHEMA
from landmarkdb.dataset import read_poses, unique_poses
from landmarkdb.logs import log
from landmarkdb.pose_graph import graph_provenance
from landmarkdb.regions import (decompose_views_dataset, no_region_message, rule_params, regions_summary,
                                view_regions_table, view_visibility)


def main(snakemake):
    inp, out, w = snakemake.input, snakemake.output, snakemake.wildcards
    algorithm, k, eps = w.algorithm, int(w.k), int(w.eps)
    p = snakemake.params
    table = read_poses(inp.poses, p.snap)
    poses = unique_poses(table)
    views, view_index, class_id = view_visibility(
        table, poses["pose"], read_parquet(inp.classes, ["image", "class"], CLASSES_SCHEMA),
        read_parquet(inp.visibility, ["pose", "class"], VISIBILITY_SCHEMA),
        {"poses": inp.poses, "classes": inp.classes, "visibility": inp.visibility})
    setting, counts = rule_params(p, poses)
    delta = setting.delta
    world, classes, dec = decompose_views_dataset(poses, views, view_index, class_id, algorithm, k, eps, setting)
    entry = regions_summary(world, dec, algorithm, k, eps, delta, p.holes, nodes="views")
    if entry["regions"] == 0:
        log.warning("%s", no_region_message(world, len(classes), k, eps, "regions.views", "view"))
    log.info("%s k=%d eps=%d delta=%d (%s holes), %d views: %s", algorithm, k, eps, delta, p.holes,
             len(views), entry)
    params = {"algorithm": algorithm, "k": k, "eps": eps, "nodes": "views", "delta": p.delta, "holes": p.holes,
              "seed": p.seed, "phi": p.phi, "connectivity": p.connectivity, "snap_spacing": p.snap,
              **graph_provenance(p.graph), **({} if counts is None else {"scaled_counts": counts.metrics()}),
              **({} if setting.improve is None else {"improve": p.improve})}
    write_parquet(view_regions_table(dec, views, poses["pose"], classes), out.regions, stage="regions",
                  params=params, inputs={"visibility": inp.visibility, "classes": inp.classes, "poses": inp.poses})
    write_text(out.metrics, json.dumps({"decomposition": [entry]}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
