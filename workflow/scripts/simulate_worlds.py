"""Snakemake script of rule simulate_worlds: one chunk of random worlds of one setting (visibility)."""

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet
from landmarkdb.errors import InputError
from landmarkdb.logs import log
from landmarkdb.simulator.runs import batch_table
from landmarkdb.simulator import generate_world, settings_from_config, world_rng, world_to_table


def main(snakemake):
    sim, name = snakemake.params.simulate, snakemake.wildcards.setting
    settings = settings_from_config(sim)
    if name not in settings:
        raise InputError("config.yaml:simulate.settings", f"no setting named {name!r}")
    params = settings[name]
    tables = []
    for w in snakemake.params.worlds:
        world, geometry = generate_world(params, world_rng(sim["seed"], params.setting, w))
        log.info("%s world %d: %d poses, %d features", name, w, world.n_poses, world.n_features)
        tables.append((w, world_to_table(world, geometry)))
    write_parquet(batch_table(tables), snakemake.output[0], stage="simulate_worlds",
                  params={"setting": name, "worlds": list(snakemake.params.worlds), "seed": sim["seed"],
                          "spacing": sim["spacing"], "connectivity": sim["connectivity"],
                          "settings": sim["settings"][name]})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
