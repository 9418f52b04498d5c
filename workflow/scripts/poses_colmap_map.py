"""Snakemake script of rule poses_colmap_map: COLMAP's incremental or global mapper on the
matches of one image-graph component, every model it builds aligned and kept.

The mapper writes to its database, so it works on a copy inside its own output folder
(colmap/<component>/<mapper>/database.db beside the models in .../sparse/<k>/); COLMAP's own
log goes to the rule's second log file (<rule log>.colmap.log).
"""

import contextlib
import json
import os
from pathlib import Path

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet, write_text
from landmarkdb.dataset import read_poses
from landmarkdb.logs import log
from landmarkdb.poses.colmap import map_component
from landmarkdb.poses.tables import poses_table


@contextlib.contextmanager
def stderr_to(path):
    """Send file descriptor 2 (where COLMAP's C++ logging goes) to ``path``."""
    saved = os.dup(2)
    with open(path, "w") as fh:
        os.dup2(fh.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params
    mapper = snakemake.wildcards.mapper
    names = json.loads(Path(inp.components).read_text())["components"][int(snakemake.wildcards.component)]
    poses = read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"])
    with stderr_to(snakemake.log.colmap):
        (q, c, reg, which), summary = map_component(mapper, inp.database, inp.images, out.model, names, poses,
                                                    threads=snakemake.threads, seed=par.seed,
                                                    options=dict(par.options))
    log.info("%s", summary)
    write_parquet(poses_table(f"colmap_{mapper}", names, q, c, reg, model=which), out.poses,
                  stage="poses", params={"mapper": mapper, "seed": par.seed,
                                         "options": dict(par.options)},
                  inputs={"database": inp.database, "poses": inp.poses})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
