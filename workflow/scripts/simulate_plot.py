"""Snakemake script of rule simulate_plot: one simulated world with one decomposition (world.png)."""

from landmarkdb import stage
from landmarkdb.artifacts import atomic_path
from landmarkdb.decomposition import coverage, decompose
from landmarkdb.errors import InputError
from landmarkdb.simulator.runs import algorithm_rng
from landmarkdb.simulator import generate_world, plot_world, settings_from_config, world_rng


def main(snakemake):
    sim = snakemake.params.simulate
    plot = sim["plot"]
    settings = settings_from_config(sim)
    if plot["setting"] not in settings:
        raise InputError("config.yaml:simulate.plot.setting",
                         f"no setting named {plot['setting']!r}")
    if plot["algorithm"] not in sim["algorithms"]:
        raise InputError("config.yaml:simulate.plot.algorithm",
                         f"{plot['algorithm']!r} is not one of simulate.algorithms")
    params = settings[plot["setting"]]
    world, geometry = generate_world(params, world_rng(sim["seed"], params.setting, plot["world"]))
    index = sim["algorithms"].index(plot["algorithm"])
    rng = algorithm_rng(sim["seed"], params.setting, plot["world"], index)
    dec = decompose(world, plot["algorithm"], sim["k"], sim["eps"], sim["delta"], rng=rng,
                    phi=sim["phi"])
    title = (f"setting {params.setting} ({plot['setting']}), world {plot['world']}: {plot['algorithm']}, "
             f"{len(dec)} regions, coverage {coverage(world, dec, sim['k'], sim['eps']):.2f} "
             f"(k={sim['k']}, eps={sim['eps']}, holes bounded by delta={sim['delta']})")
    fig = plot_world(world, geometry, dec, title=title)
    with atomic_path(snakemake.output[0]) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
