"""Hold-out check of the localizer library on a finished dataset run (before the query stage).

Every ``--every``-th database pose is held out: its four images become a rig query (and its
first image a single-image query), and the databases are built without those poses' members
(descriptors and 3-D points). Points are triangulated from the TRUE cameras (gt/cameras.parquet,
so camera height = 1.0 m in their frame) with ``localize.points.triangulate``. Region structure
comes from the setting's decomposition of all poses (the held-out poses' visibility was part of
it: a mild optimism for region choice, none for descriptors or geometry). Held-out poses lie on the
grid, 25 cm from their neighbours: easier than the stage's off-grid queries. The true base yaw
of a rig query is the mean of its images' true yaws minus their offsets (each image has ~1 deg
of its own yaw error, so a rig is rigid only to ~1 deg); a single-image query is the pose's
first image, scored against that image's true yaw.

    .venv/bin/python benchmarks/localize_holdout.py /work/main/data/room --settings B.2_k6_e1
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from landmarkdb.dataset import read_camera, read_poses, unique_poses
from landmarkdb.landmarks import LANDMARKS_SCHEMA, member_rows, observations
from landmarkdb.localize import (LocalizeParams, Prior, Query, full_database, image_poses, k_cover,
                                 localize_full, localize_regions, nearest_pose, random_subset,
                                 region_database, subset, summarization_ilp, visibility_rows)
from landmarkdb.localize.points import PointParams, triangulate
from landmarkdb.poses.tables import image_index

THRESHOLDS = ((0.25, 2.0), (0.5, 5.0), (5.0, 10.0))
CONFIG = yaml.safe_load((Path(__file__).resolve().parents[1] / "config.yaml").read_text())


def _points(obs: pa.Table, features: pa.Table, cams: pa.Table, camera, names) -> pa.Table:
    img = image_index(obs.column("image"), names, "observations")
    q = np.c_[tuple(np.asarray(cams.column(c)) for c in ("qw", "qx", "qy", "qz"))]
    c = np.c_[tuple(np.asarray(cams.column(k)) for k in ("center_x", "center_y", "center_z"))]
    order = image_index(cams.column("image"), names, "cameras")
    qn, cn = np.empty_like(q), np.empty_like(c)
    qn[order], cn[order] = q, c
    return triangulate(camera, np.asarray(obs.column("class")), np.asarray(obs.column("x"), float),
                       np.asarray(obs.column("y"), float), np.asarray(obs.column("size"), float),
                       qn[img], cn[img], PointParams(**CONFIG["localize"]["points"])).table


def _queries(features: pa.Table, cams: pa.Table, held: np.ndarray) -> list[tuple[Query, dict]]:
    out = []
    f_img = features.column("image").to_numpy(zero_copy_only=False)
    c_img = cams.column("image").to_pylist()
    desc = np.asarray(features.column("descriptor").combine_chunks().flatten()).reshape(-1, 128)
    xy = np.c_[np.asarray(features.column("x")), np.asarray(features.column("y"))]
    for p in held:
        names = [f"p{p:04d}_h{h:03d}.png" for h in (0, 90, 180, 270)]
        kp, ds = [], []
        for n in names:
            at = np.flatnonzero(f_img == n)
            kp.append(xy[at].astype(np.float64))
            ds.append(desc[at].astype(np.float32))
        r = [c_img.index(n) for n in names]
        yaw = np.radians(np.asarray(cams.column("yaw_deg").take(pa.array(r))) - [0, 90, 180, 270])
        x, y = cams.column("center_x")[r[0]].as_py(), cams.column("center_y")[r[0]].as_py()
        rig = float(np.degrees(np.arctan2(np.sin(yaw).mean(), np.cos(yaw).mean())))  # mean heading
        out.append((Query(tuple(kp), tuple(ds), (0.0, 90.0, 180.0, 270.0)),
                    {"rig": (x, y, rig), "single": (x, y, float(np.degrees(yaw[0])))}))
    return out


def _single(q: Query) -> Query:
    return Query(q.keypoints[:1], q.descriptors[:1], q.yaw_offsets_deg[:1])


def _row(name: str, db, ests, truths) -> str:
    dx = np.array([np.hypot(e.x - t[0], e.y - t[1]) for e, t in zip(ests, truths)])
    dy = np.array([abs((e.yaw_deg - t[2] + 180) % 360 - 180) for e, t in zip(ests, truths)])
    ok = np.array([e.success for e in ests])
    rec = [np.mean(ok & (dx < a) & (dy < b)) for a, b in THRESHOLDS]
    sec = np.array([e.seconds for e in ests])
    med = (np.nanmedian(dx[ok]), np.nanmedian(dy[ok])) if ok.any() else (np.nan, np.nan)
    return (f"| {name} | {db.n_points} | {db.n_descriptors} | {db.nbytes / 1e6:.2f} | "
            + " | ".join(f"{100 * r:.0f}" for r in rec)
            + f" | {med[0]:.3f} | {med[1]:.2f} | {100 * (1 - ok.mean()):.0f} | {1000 * np.median(sec):.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("--settings", nargs="+", default=["B.2_k6_e1"])
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--solver", default="planar")
    ap.add_argument("--descriptors", nargs="+", default=["representative", "members"])
    ap.add_argument("--ilp-node-limit", type=int, default=10000)
    args = ap.parse_args()
    d = args.data
    camera = read_camera(d / "camera.yaml")
    poses = read_poses(d / "poses.csv")
    names = poses.column("image").to_pylist()
    cams = pq.read_table(d / "gt/cameras.parquet")
    features = pq.read_table(d / "features.parquet", columns=["image", "keypoint", "x", "y", "size",
                                                              "descriptor"])
    classes = pq.read_table(d / "classes.parquet", columns=["image", "keypoint", "pose", "class"])
    all_pose = np.unique(np.asarray(poses.column("pose")))
    held = all_pose[:: args.every]
    obs = observations(classes, features)
    f_rows = member_rows(classes, features)[2]
    obs = obs.append_column("size", features.column("size").take(pa.array(f_rows)))
    keep = ~np.isin(np.asarray(obs.column("pose")), held)
    obs = obs.filter(pa.array(keep))
    t0 = time.perf_counter()
    points = _points(obs, features, cams, camera, names)
    print(f"held-out poses: {len(held)}; members kept {obs.num_rows}; points {points.num_rows} "
          f"({time.perf_counter() - t0:.1f} s)")
    queries = _queries(features, cams, held)
    params = LocalizeParams(**{**CONFIG["localize"]["localizer"], "solver": args.solver})
    print(params)
    full = full_database(points, obs)
    ip = image_poses(full, poses)
    print("| method | points | descriptors | MB | R(.25,2) | R(.5,5) | R(5,10) | med m | med deg | fail % | ms |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for protocol, pick in (("rig", lambda q: q), ("single", _single)):
        qs = [pick(q) for q, _ in queries]
        truths = [t[protocol] for _, t in queries]

        def run(name, db, fn):
            ests = [fn(db, q, np.random.default_rng(i)) for i, q in enumerate(qs)]
            print(_row(f"{protocol} {name}", db, ests, truths), flush=True)

        run("nearest", full, lambda db, q, r: nearest_pose(db, ip, q, params))
        fulls = {d: full_database(points, obs, d) for d in args.descriptors}
        for desc, fdb in fulls.items():
            run(f"full {desc}", fdb, lambda db, q, r: localize_full(db, q, camera, 1.0, params, r))
        vis_pose, vis_cls = visibility_rows(obs, full)
        for s in [s for s in args.settings if s != "none"]:
            regions = pq.read_table(d / "regions" / f"{s}.parquet")
            prior = _next_pose_priors(poses, held + 1)  # the position of the next grid pose
            for desc in args.descriptors:
                rdb = region_database(LANDMARKS_SCHEMA.empty_table(), regions, points, obs, poses, desc, s)
                run(f"regions {s} {desc}", rdb, lambda db, q, r: localize_regions(db, q, camera, 1.0, params, r))
                ests = [localize_regions(rdb, q, camera, 1.0, params, np.random.default_rng(i), p)
                        for i, (q, p) in enumerate(zip(qs, prior))]
                print(_row(f"{protocol} online {s} {desc}", rdb, ests, truths)
                      + f" searched {np.mean([e.descriptors_searched for e in ests]):.0f} of "
                        f"{rdb.n_descriptors}", flush=True)
            n, k = rdb.n_points, int(np.median(rdb.regions.size))
            chosen = {"kcover": k_cover(vis_pose, vis_cls, n, k),
                      "random": random_subset(vis_cls, n, np.random.default_rng(0)),
                      "ilp": summarization_ilp(vis_pose, vis_cls, n, k, args.ilp_node_limit)}
            for name, classes in chosen.items():
                for desc, fdb in fulls.items():
                    run(f"{name} {s} {desc}", subset(fdb, classes, name),
                        lambda db, q, r: localize_full(db, q, camera, 1.0, params, r))


def _next_pose_priors(poses: pa.Table, ids: np.ndarray) -> list[Prior | None]:
    """Per pose id its nominal position as an on-line :class:`Prior` (None if there is no such pose)."""
    up = unique_poses(poses)
    at = {int(p): (float(x), float(y)) for p, x, y in zip(up["pose"], up["x"], up["y"])}
    return [Prior(*at[int(p)], np.nan) if int(p) in at else None for p in ids]


if __name__ == "__main__":
    main()
