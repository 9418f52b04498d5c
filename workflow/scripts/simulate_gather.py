"""Snakemake script of rule simulate_gather: all measurement rows in data/sim/decompositions.parquet."""

import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.simulator.runs import ROW_SCHEMA


def main(snakemake):
    inp = snakemake.input
    paths = [*inp.chunks, *inp.optimum]
    table = pa.concat_tables([read_parquet(p, ROW_SCHEMA.names).select(ROW_SCHEMA.names)
                              .cast(ROW_SCHEMA) for p in paths])
    sim = snakemake.params.simulate
    keys = ("worlds", "first_world", "seed", "k", "eps", "delta", "bounded_deltas", "phi", "algorithms", "optimum")
    write_parquet(table, snakemake.output[0], stage="simulate", params={key: sim[key] for key in keys},
                  inputs={p: p for p in paths})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
