"""Snakemake script of rule simulate_decompose: every algorithm in every (delta, hole mode) run on a
chunk of worlds."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.simulator.runs import SimParams, decompose_batch


def main(snakemake):
    sim, source = snakemake.params.simulate, snakemake.input[0]
    table = decompose_batch(SimParams.from_config(sim, snakemake.params.improve), snakemake.wildcards.setting, read_parquet(source), source)
    keys = ("k", "eps", "delta", "bounded_deltas", "phi", "algorithms", "seed")
    write_parquet(table, snakemake.output[0], stage="simulate_decompose",
                  params={key: sim[key] for key in keys}, inputs={"worlds": source})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
