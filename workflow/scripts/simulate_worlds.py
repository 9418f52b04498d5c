"""Snakemake script of rule simulate_worlds: one chunk of random worlds of one setting (visibility)."""

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet
from landmarkdb.simulator.runs import SimParams, world_batch


def main(snakemake):
    sim, name = snakemake.params.simulate, snakemake.wildcards.setting
    table = world_batch(SimParams.from_config(sim, snakemake.params.improve), name, snakemake.params.worlds)
    write_parquet(table, snakemake.output[0], stage="simulate_worlds",
                  params={"setting": name, "worlds": list(snakemake.params.worlds), "seed": sim["seed"],
                          "spacing": sim["spacing"], "connectivity": sim["connectivity"],
                          "settings": sim["settings"][name]})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
