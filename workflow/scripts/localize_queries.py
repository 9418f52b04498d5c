"""Snakemake script of rule render_queries: a preset's query set (data/<d>/queries/) and its truth."""

from landmarkdb import stage
from landmarkdb.localize.queries import QueryPlanParams, query_plan
from landmarkdb.render.synthesize import render_views


def main(snakemake):
    out, par = snakemake.output, snakemake.params
    params = QueryPlanParams.from_config(par.queries, snakemake.wildcards.dataset)
    poses, cameras = query_plan(par.preset, params)
    render_views(par.preset, poses, cameras, out.images, out.poses, out.camera, out.cameras,
                 noise_seed=(params.seed, 3), threads=snakemake.threads,
                 params={"preset": par.preset, "queries": vars(params)})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
