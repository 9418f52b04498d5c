"""Snakemake script of rule simulate_optimum: exact optimum and every algorithm on windows of worlds."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.simulator.runs import SimParams, optimum_batch


def main(snakemake):
    sim = snakemake.params.simulate
    batches = ((source, read_parquet(source)) for source in snakemake.input)
    table = optimum_batch(SimParams.from_config(sim, snakemake.params.improve), snakemake.wildcards.setting, batches)
    keys = ("k", "eps", "phi", "algorithms", "seed", "first_world", "optimum")
    inputs = {f"worlds_{i}": p for i, p in enumerate(snakemake.input)}
    write_parquet(table, snakemake.output[0], stage="simulate_optimum",
                  params={key: sim[key] for key in keys}, inputs=inputs)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
