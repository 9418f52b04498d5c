"""Snakemake script of rule localize_metrics: the "localization" metrics fragment from every
per-query table of the localize stage and the query set's truth."""

import json
from pathlib import Path

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, read_provenance, read_seconds, write_text
from landmarkdb.localize.metrics import aim, localization_summary, online_savings, pose_errors
from landmarkdb.localize.queries import read_queries
from landmarkdb.logs import log


def main(snakemake):
    queries = read_queries(snakemake.params.queries)
    methods, columns = {}, {}
    for path in snakemake.input.tables:
        name = Path(path).stem
        table = read_parquet(path)
        col = {c: table.column(c).to_numpy(zero_copy_only=False) for c in table.column_names}
        col["seconds"] = np.asarray(read_seconds(path, table.num_rows))
        columns[name] = col
        entry = {"database": read_provenance(path)["database"]}
        protocol = np.asarray(col["protocol"]).astype(str)
        pos = yaw = None
        if queries.has_truth:
            pos, yaw = pose_errors(np.c_[col["x"], col["y"]], col["yaw_deg"], queries.truth_xy,
                                   queries.truth_yaw_deg)
        region = name.startswith(("regions_", "online_"))
        for p in sorted(set(protocol)):
            sel = protocol == p
            entry[p] = localization_summary(col["success"][sel], None if pos is None else pos[sel],
                                            None if yaw is None else yaw[sel], col["seconds"][sel],
                                            col["matches"][sel],
                                            col["region_has_nearest"][sel] if region else None)
        methods[name] = entry
    online = {}
    for name in methods:
        if name.startswith("online_"):
            setting = name[len("online_"):]
            online[setting] = online_savings(columns[f"regions_{setting}"], columns[name])
    fragment = {"methods": methods, "online": online, "truth": queries.has_truth,
                "aim": {p: aim(methods, p) for p in ("rig", "single")}}
    log.info("aim: %s", fragment["aim"])
    write_text(snakemake.output.metrics,
               json.dumps({"localization": fragment}, indent=1, sort_keys=True, allow_nan=False) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
