"""Snakemake script of rule simulate_plot: one simulated world with one decomposition (world.png)."""

from landmarkdb import stage
from landmarkdb.artifacts import atomic_path
from landmarkdb.simulator.runs import SimParams, plot_decomposition


def main(snakemake):
    sim = snakemake.params.simulate
    plot = sim["plot"]
    fig = plot_decomposition(SimParams.from_config(sim, snakemake.params.improve), plot["setting"], plot["world"], plot["algorithm"])
    with atomic_path(snakemake.output[0]) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
