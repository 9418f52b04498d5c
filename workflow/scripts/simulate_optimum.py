"""Snakemake script of rule simulate_optimum: exact optimum and every algorithm on windows of worlds."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.logs import log
from landmarkdb.simulator.runs import EXACT, optimum_rows, rows_table, unbatch, warm_up
from landmarkdb.simulator import settings_from_config


def main(snakemake):
    sim, name = snakemake.params.simulate, snakemake.wildcards.setting
    opt = sim["optimum"]
    setting = settings_from_config(sim)[name].setting
    warm_up(sim["algorithms"], sim["k"], sim["eps"])
    rows = []
    for source in snakemake.input:
        for w, world, ij in unbatch(read_parquet(source), source):
            if w >= sim["first_world"] + opt["worlds"]:
                continue
            new = optimum_rows(name, setting, w, world, ij, opt["window"], sim["algorithms"],
                               sim["k"], sim["eps"], sim["phi"], sim["seed"], opt["time_limit_s"],
                               opt["node_limit"])
            exact = next(r for r in new if r["algorithm"] == EXACT)
            log.info("%s world %d window (%d poses): %s %s regions in %.1f s; %s", name, w,
                     exact["poses"], exact["optimum_status"], exact["optimum"], exact["seconds"],
                     ", ".join(f"{r['algorithm']} {r['regions']}" for r in new if r is not exact))
            rows += new
    keys = ("k", "eps", "phi", "algorithms", "seed", "first_world", "optimum")
    inputs = {f"worlds_{i}": p for i, p in enumerate(snakemake.input)}
    write_parquet(rows_table(rows), snakemake.output[0], stage="simulate_optimum",
                  params={key: sim[key] for key in keys}, inputs=inputs)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
