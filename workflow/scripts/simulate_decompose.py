"""Snakemake script of rule simulate_decompose: every algorithm in every (delta, hole mode) run on a
chunk of worlds."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.logs import log
from landmarkdb.simulator.runs import rows_table, runs_of, unbatch, warm_up, world_rows
from landmarkdb.simulator import settings_from_config

CHECK_EVERY = 5  # verify every decomposition of every 5th world of a chunk (check_decomposition)


def main(snakemake):
    sim, name = snakemake.params.simulate, snakemake.wildcards.setting
    setting = settings_from_config(sim)[name].setting
    runs = runs_of(sim)
    warm_up(sim["algorithms"], sim["k"], sim["eps"])
    rows = []
    source = snakemake.input[0]
    for n, (w, world, _) in enumerate(unbatch(read_parquet(source), source)):
        check = n % CHECK_EVERY == 0
        rows += world_rows(name, setting, w, world, sim["algorithms"], sim["k"], sim["eps"], runs,
                           sim["phi"], sim["seed"], check)
        latest = rows[-len(runs) * len(sim["algorithms"]):]
        log.info("%s world %d: %s", name, w, ", ".join(
            f"{r['algorithm']}@{r['holes']} {r['delta']} {r['regions']}" for r in latest))
    keys = ("k", "eps", "delta", "bounded_deltas", "phi", "algorithms", "seed")
    write_parquet(rows_table(rows), snakemake.output[0], stage="simulate_decompose",
                  params={key: sim[key] for key in keys}, inputs={"worlds": source})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
