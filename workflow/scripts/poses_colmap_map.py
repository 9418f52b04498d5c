"""Snakemake script of rule poses_colmap_map: COLMAP's incremental or global mapper on the
matches of one image-graph component, every model it builds aligned and kept.

The mapper writes to its database, so it works on a copy inside its own output folder
(colmap/<component>/<mapper>/database.db beside the models in .../sparse/<k>/); COLMAP's own
log goes to the rule's second log file (<rule log>.colmap.log).
"""

import contextlib
import json
import os
import shutil
from pathlib import Path

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet, write_text
from landmarkdb.poses.colmap import map_database, metric_poses
from landmarkdb.dataset import read_poses
from landmarkdb.logs import log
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
    names = json.loads(Path(inp.components).read_text())["components"][
        int(snakemake.wildcards.component)]
    poses = read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"])
    row = {name: r for r, name in enumerate(poses.column("image").to_pylist())}
    rows = [row[name] for name in names]
    targets = np.c_[np.asarray(poses.column("x"))[rows], np.asarray(poses.column("y"))[rows],
                    np.zeros(len(names))]
    model = Path(out.model)
    model.mkdir(parents=True, exist_ok=True)
    database = model / "database.db"
    shutil.copyfile(inp.database, database)
    with stderr_to(snakemake.log.colmap):
        models, seconds = map_database(mapper, database, inp.images, model / "sparse",
                                       threads=snakemake.threads, seed=par.seed,
                                       options=dict(par.options))
    q, c, reg, which = metric_poses(models, names, targets)
    summary = {"map_seconds": seconds, "registered": int(reg.sum()),
               "points3D": sum(rec.num_points3D() for rec in models),
               "models": [{"sparse": k, "images": rec.num_reg_images(),
                           "points3D": rec.num_points3D()} for k, rec in enumerate(models)]}
    log.info("%s", summary)
    write_parquet(poses_table(f"colmap_{mapper}", names, q, c, reg, model=which), out.poses,
                  stage="poses", params={"mapper": mapper, "seed": par.seed,
                                         "options": dict(par.options)},
                  inputs={"database": inp.database, "poses": inp.poses})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
