"""The sections of the dataset report, one function each: (Section, named figure PNGs).

Each section reads only what it needs from :class:`ReportData` and says so in words when a stage
produced nothing to show (no ground truth, no class surviving the filter, no region).
"""

from __future__ import annotations

import json

import numpy as np
import pyarrow.compute as pc
from scipy.spatial import cKDTree

from ..decomposition import k_coverable
from ..dataset import unique_poses
from ..poses.tables import CENTRE, QUAT_CFW
from ..thesis import LAB_REGIONS as THESIS_REGIONS
from ..regions import visibility_world
from . import figures as fg
from . import html as h
from .data import VIEWS_SUFFIX, ReportData, keypoints_per_image, parse_setting, region_poses, stage_times
from .maps import decomposition_map, visibility_thumbnails

Figures = dict[str, bytes]


def _grid_spacing(xy: np.ndarray) -> float:
    """Median distance of a pose to its nearest other pose (the grid spacing), 1 if undefined."""
    if len(xy) < 2:
        return 1.0
    d, _ = cKDTree(xy).query(xy, k=2)
    return float(np.median(d[:, 1])) or 1.0


def dataset_section(data: ReportData) -> tuple[h.Section, Figures]:
    images = data.poses.num_rows
    u = unique_poses(data.poses)
    ni, nj = data.grid().shape
    spacing = _grid_spacing(np.c_[u["x"], u["y"]])
    rows: list[list[object]] = [
        ["images", images],
        ["poses", len(u["pose"])],
        ["images per pose", _ratio(images, len(u["pose"]))],
        ["pose grid (cells along i × j)", f"{ni} × {nj}"] if data.graph is None else
        ["pose graph (no grid indices)", f"{data.graph['kind']}, {int(data.adjacency().nnz // 2)} edges"],
        ["grid spacing (m, median nearest-pose distance)", spacing],
        ["x range (m)", _fmt_range(u["x"])],
        ["y range (m)", _fmt_range(u["y"])],
        ["ground truth", ("yes (rendered preset)" if "purity" in data.metrics.get("classes", {})
                          else "yes (poses only: gt/cameras.parquet)") if data.has_truth()
         else "no (user dataset)"],
    ]
    figs: Figures = {}
    parts = []
    if data.features is None:
        parts.append(h.note("features.parquet is not available: no keypoint statistics."))
        figs["keypoints"] = fg.png(fg.message("no features"))
    else:
        counts = keypoints_per_image(data.poses, data.features)
        rows += [["keypoints (all images)", int(counts.sum())],
                 ["keypoints per image: mean", float(counts.mean())],
                 ["keypoints per image: median", float(np.median(counts))],
                 ["keypoints per image: min", int(counts.min())],
                 ["keypoints per image: max", int(counts.max())],
                 ["images without keypoints", int((counts == 0).sum())]]
        figs["keypoints"] = fg.png(fg.histogram(counts, "SIFT keypoints per image", "Keypoints per image"))
    body = h.row(h.table(["quantity", "value"], rows),
                 h.figure(figs["keypoints"], "histogram of keypoints per image",
                          "SIFT keypoints per image (thesis: about 420 per image with Lowe's SIFT)."))
    return h.Section("dataset", "Dataset", "".join(parts) + body), figs


def _ratio(a: int, b: int) -> int | float | None:
    """a / b, as an int when it divides evenly."""
    if not b:
        return None
    return a // b if a % b == 0 else a / b


def _fmt_range(values: np.ndarray) -> str:
    return f"{h.fmt(float(np.min(values)))} to {h.fmt(float(np.max(values)))}"


def _histogram_bins(hist: dict) -> tuple[list[str], list[int]]:
    """Bins of a ``poses_per_class_histogram`` ("1", "3-4", ">=129") in increasing order."""
    def low(label: str) -> int:
        return int(label.lstrip(">=").split("-")[0])
    labels = sorted(hist, key=low)
    return labels, [int(hist[b]) for b in labels]


_CLASS_ROWS = [
    ("image_features", "image features (keypoints)"),
    ("image_features_retained", "image features in retained classes"),
    ("classes_retained", "classes retained"),
    ("classes_retained_min2_poses", "… seen from ≥ 2 poses"),
    ("classes_retained_min16_poses", "… seen from ≥ 16 poses (thesis: 897)"),
    ("mean_classes_per_pose", "mean classes per pose"),
    ("mean_classes_per_pose_min2_poses", "mean classes per pose (classes seen from ≥ 2 poses)"),
    ("mutual_matches", "mutual nearest-neighbour matches"),
    ("one_way_matches", "one-way matches"),
    ("eps", "eps: pose-graph distance of compared poses (hops)"),
    ("tau", "tau: largest descriptor distance of a match"),
]
_TRUTH_ROWS = [
    ("purity", "purity: share of classes (≥ 2 poses) whose keypoints are all one scene feature"),
    ("purity_min16_poses", "purity of the classes seen from ≥ 16 poses"),
    ("purity_majority", "share of classes (≥ 2 poses) without a wrong keypoint (one that is not the "
                        "scene feature of the class's most agreed-with keypoint)"),
    ("pairwise_precision", "precision: keypoint pairs in one class that are one scene feature"),
    ("pairwise_recall", "recall: keypoint pairs of one scene feature (poses ≤ eps apart) in one class"),
    ("truth_classes_evaluated", "classes evaluated (seen from ≥ 2 poses)"),
    ("impure_classes", "impure classes"),
    ("wrong_image_features", "wrongly classified image features (thesis: 1)"),
    ("repeated_texture_classes_retained", "retained classes on repeated textures"),
]


def classes_section(data: ReportData) -> tuple[h.Section, Figures]:
    c = data.metrics.get("classes")
    if not c:
        figs = {"poses_per_class": fg.png(fg.message("no classes metrics"))}
        return h.Section("classes", "Feature classes", h.note("No classes metrics in metrics.json.")), figs
    rows = [[label, c[key]] for key, label in _CLASS_ROWS if key in c]
    excluded = c.get("classes_excluded", {})
    features_excluded = c.get("image_features_excluded", {})
    exclusion = [[reason.replace("+", " and ").replace("_", " "), n, features_excluded.get(reason)]
                 for reason, n in sorted(excluded.items(), key=lambda kv: -kv[1])]
    labels, counts = _histogram_bins(c.get("poses_per_class_histogram", {}))
    figs = {"poses_per_class": fg.png(fg.bars(labels, counts, "poses the class is seen from",
                                              "retained classes", "Poses per class"))}
    parts = [h.paragraph("Keypoints of poses at most eps hops apart are matched; mutual matches join "
                         "classes, and a class with a one-way match or with two keypoints in one pose "
                         "is excluded as ambiguous (thesis Algorithm 6.3). Unless switched off, a class "
                         "whose keypoints' viewing rays from the nominal poses do not meet in one scene "
                         "point is excluded too (inconsistent geometry; ours)."),
             h.row(h.table(["quantity", "value"], rows, caption="Classes"),
                   h.figure(figs["poses_per_class"], "histogram of poses per class",
                            "Retained classes by the number of poses they are seen from."))]
    side = []
    if exclusion:
        side.append(h.table(["excluded because", "classes", "image features"], exclusion,
                            caption="Excluded classes by reason"))
    if "purity" in c:
        truth = [[label, c[key]] for key, label in _TRUTH_ROWS if key in c]
        side.append(h.table(["against the rendered ground truth", "value"], truth,
                            caption="Ground truth: the 3-D surface point behind every keypoint"))
    else:
        side.append(h.note("No ground truth for this dataset: class purity, precision and recall "
                           "need a rendered preset.", info=True))
    parts.append(h.row(*side))
    if "geometry_check_off" in c:  # the level-camera check switched itself off (classes_geometry)
        parts.insert(1, h.note(c["geometry_check_off"]))
    return h.Section("classes", "Feature classes", "".join(parts)), figs


_METHODS = ("ours", "ours_refined", "colmap_incremental", "colmap_global")


def _method_arrays(data: ReportData, method: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(centres, quaternions, registered) of one method in poses.csv image order, or None."""
    if data.fitted is None:
        return None
    t = data.fitted.filter(pc.equal(data.fitted.column("method"), method))
    if t.num_rows == 0:
        return None
    row_of = {name: r for r, name in enumerate(t.column("image").to_pylist())}
    order = np.array([row_of.get(name, -1) for name in data.poses.column("image").to_pylist()])
    have = order >= 0
    take = np.where(have, order, 0)
    col = lambda name: np.asarray(t.column(name).to_numpy(), float)[take]  # noqa: E731
    centres = np.column_stack([col(c) for c in CENTRE])  # the columns of poses.tables.POSES_SCHEMA
    quats = np.column_stack([col(c) for c in QUAT_CFW])
    registered = np.asarray(t.column("registered").fill_null(False).to_numpy(), bool)[take] & have
    registered &= np.isfinite(centres).all(axis=1) & np.isfinite(quats).all(axis=1)
    return centres, quats, registered


def _unregistered_and_tilt(ours: dict | None) -> list[str]:
    """Sentences on the images our fit left out (and why) and on the frame's levelling."""
    if not isinstance(ours, dict):
        return []
    out = [f"Our fit left {h.fmt(n)} images unregistered: {reason}."
           for reason, n in (ours.get("unregistered_images") or {}).items()]
    if ours.get("poses_fixed_by_distance_prior"):
        out.append(f"{h.fmt(ours['poses_fixed_by_distance_prior'])} poses are placed with the "
                   "nominal distances (directions alone leave them free).")
    if ours.get("camera_tilt_deg_median") is not None:
        slope = ours.get("path_plane_tilt_deg")
        out.append(f"Levelled with the cameras' own up direction: residual camera tilt "
                   f"{h.fmt(ours['camera_tilt_deg_median'])}° median, "
                   f"{h.fmt(ours.get('camera_tilt_deg_max'))}° max"
                   + (f"; the camera centres' plane slopes by {h.fmt(slope)}°." if slope is not None
                      else "."))
    return out


def _model_rows(label: str, method: dict, images: int) -> list[list]:
    """One table row per model of a method that built several (COLMAP: one or more per
    connected component of the image graph), each scored after its own alignment."""
    models = method.get("models") or []
    if len(models) < 2:
        return []
    return [[f"{label}, model {m.get('model')} (component {h.fmt(m.get('component'))})",
             f"{h.fmt(m.get('registered'))} / {h.fmt(images)}", m.get("compared"),
             m.get("rot_err_deg_median"), m.get("rot_err_deg_max"), m.get("pos_err_m_median"), None,
             None] for m in models]


def poses_section(data: ReportData) -> tuple[h.Section, Figures]:
    p = data.metrics.get("poses", {})
    images = p.get("images", data.poses.num_rows)
    rows = []
    for m in _METHODS:
        e = p.get(m)
        if not isinstance(e, dict):
            continue
        rows.append([fg.METHOD_LABELS[m], f"{h.fmt(e.get('registered'))} / {h.fmt(images)}",
                     e.get("compared"), e.get("rot_err_deg_median"), e.get("rot_err_deg_max"),
                     e.get("pos_err_m_median"), e.get("seconds"), fg.METHOD_LABELS.get(e.get("reference"),
                                                                                         e.get("reference"))])
        rows += _model_rows(fg.METHOD_LABELS[m], e, images)
    truth = data.has_truth()
    if truth and rows:
        rows.append([fg.METHOD_LABELS["truth"], f"{h.fmt(images)} / {h.fmt(images)}", None, 0.0, 0.0, 0.0,
                     None, "(the reference)"])
    parts = [h.paragraph("Every method starts from the same keypoints and matches. Errors are taken "
                         "after the similarity that best maps a method's camera centres onto the "
                         "reference's; seconds count pair estimation and fit (ours) or COLMAP's "
                         "two-view verification and mapping. COLMAP runs once per connected "
                         "component of the image graph and may build several models (each in its "
                         "own gauge): its row counts the images of every model and pools their "
                         "errors, each model aligned on its own; the rows below it score each "
                         "model.")]
    if rows:
        parts.append(h.table(["method", "registered", "compared", "rotation error median (deg)",
                              "rotation error max (deg)", "position error median (m)", "seconds",
                              "reference"], rows, caption="Pose fit"))
    else:
        parts.append(h.note("No pose metrics in metrics.json."))
    if not truth and rows:
        parts.append(h.note("No ground truth: each method is compared with another one (column "
                            "“reference”), so the errors measure agreement, not accuracy.", info=True))
    extra = []
    if isinstance(p.get("pairs"), dict):
        q = p["pairs"]
        extra.append(f"Image pairs: {h.fmt(q.get('candidates'))} candidates, {h.fmt(q.get('estimated'))} "
                     f"with a relative pose (median {h.fmt(q.get('inliers_median'))} inliers), "
                     f"{h.fmt(q.get('colmap_verified'))} verified by COLMAP.")
    for mapper in ("incremental", "global"):  # the mappers that ran (poses.colmap.mappers)
        if p.get(f"speedup_vs_colmap_{mapper}") is not None:
            extra.append(f"Ours is {h.fmt(p[f'speedup_vs_colmap_{mapper}'])}× as fast as COLMAP's "
                         f"{mapper} mapper.")
    extra += _unregistered_and_tilt(p.get("ours"))
    if extra:
        parts.append(h.paragraph(" ".join(extra)))
    methods = {m: a for m in (*_METHODS, "truth") if (a := _method_arrays(data, m)) is not None}
    nominal = np.c_[data.poses.column("x").to_numpy(), data.poses.column("y").to_numpy()]
    u = unique_poses(data.poses)
    fig = fg.pose_fit(nominal, methods, _grid_spacing(np.c_[u["x"], u["y"]]))
    figs = {"pose_fit": fg.png(fig, dpi=90)}
    parts.append(h.figure(figs["pose_fit"], "fitted versus nominal camera positions",
                          "Fitted camera centres (dots) against the nominal positions of poses.csv "
                          "(grey crosses); thin lines join each image's nominal and fitted position, "
                          "arrows show the fitted viewing direction."))
    return h.Section("poses", "Pose fit", "".join(parts)), figs


def _thumbnail_classes(stats: dict[str, np.ndarray], kept_n: int = 4, dropped_n: int = 4) -> list[int]:
    """Row numbers of filter_stats worth a thumbnail: kept classes at the size quantiles 100, 67, 33
    and 0 %, then for the most frequent drop reasons the largest dropped class of each."""
    kept = np.flatnonzero(stats["kept"])
    picks: list[int] = []
    if len(kept):
        order = kept[np.lexsort((stats["class"][kept], -stats["area_after"][kept]))]
        at = np.unique(np.round(np.linspace(0, len(order) - 1, min(kept_n, len(order)))).astype(int))
        picks += order[at].tolist()
    reasons = stats["reason"][~stats["kept"]]
    names, counts = np.unique(reasons.astype(str), return_counts=True)
    for reason in names[np.argsort(-counts, kind="stable")][:dropped_n]:
        rows = np.flatnonzero(~stats["kept"] & (stats["reason"].astype(str) == reason))
        picks.append(int(rows[np.lexsort((stats["class"][rows], -stats["area_before"][rows]))][0]))
    return picks


def _areas(table, classes: np.ndarray) -> dict[int, np.ndarray]:
    """Pose ids seen by each of ``classes`` in a (pose, class) table."""
    if table is None or table.num_rows == 0:
        return {int(c): np.zeros(0, np.int64) for c in classes}
    pose, cls = np.asarray(table.column("pose")), np.asarray(table.column("class"))
    return {int(c): pose[cls == c] for c in classes}


def filtering_section(data: ReportData) -> tuple[h.Section, Figures]:
    f = data.metrics.get("filtering", {})
    c = data.metrics.get("classes", {})
    thesis = f.get("thesis", {})
    rows = [
        ["classes before filtering", f.get("classes_before"), None],
        ["classes seen from ≥ 16 poses", c.get("classes_retained_min16_poses"),
         thesis.get("classes_before")],
        ["classes after filtering", f.get("classes_after"), thesis.get("classes_after")],
        ["visibility region size before: mean (poses)", f.get("region_poses_mean_before"), None],
        ["visibility region size before: median (poses)", f.get("region_poses_median_before"), None],
        ["visibility region size after: mean (poses)", f.get("region_poses_mean"),
         thesis.get("region_poses_mean")],
        ["visibility region size after: median (poses)", f.get("region_poses_median"),
         thesis.get("region_poses_median")],
    ] + [[f"dropped: {r.replace('_', ' ')}", n, None] for r, n in sorted(f.get("dropped", {}).items())]
    parts = [h.paragraph("A class is kept when it is seen from enough poses, its largest connected "
                         "visibility component contains a complete block of grid poses, and something "
                         "is left after convexity trimming (thesis §6.2.2, §8.3.2). The thesis counts "
                         "only classes seen from at least 16 poses before filtering."),
             h.table(["quantity", "this dataset", "thesis (6 m × 3 m lab)"], rows, caption="Filtering")]
    if f.get("scaled_counts"):  # a capture without a grid: the thresholds used, and why
        parts.insert(1, h.paragraph(f["scaled_counts"]["why"] + "."))
    figs: Figures = {}
    if data.filter_stats is None:
        parts.append(h.note("filter_stats.parquet is not available."))
        figs["region_sizes"] = fg.png(fg.message("no filter statistics"))
        figs["visibility_regions"] = fg.png(fg.message("no filter statistics"))
        return h.Section("filtering", "Filtering", "".join(parts)), figs
    s = data.filter_stats
    stats = {k: np.asarray(s.column(k).to_pylist(), dtype=object if k == "reason" else None)
             for k in ("class", "area_before", "area_after", "kept", "reason")}
    stats["kept"] = stats["kept"].astype(bool)
    stats["reason"] = np.where(stats["kept"], "", stats["reason"])
    figs["region_sizes"] = fg.png(fg.region_sizes(stats["area_before"], stats["area_after"][stats["kept"]],
                                                  thesis or None))
    parts.append(h.figure(figs["region_sizes"], "histogram of visibility region sizes",
                          "Feature visibility regions by size before and after filtering (like thesis "
                          "Fig. 8.7, whose filtered regions have mean 33 and median 23 poses)."))
    picks = _thumbnail_classes(stats)
    classes = stats["class"][picks]
    before, after = _areas(data.visibility, classes), _areas(data.visibility_filtered, classes)
    grid = data.grid()
    areas = []
    for row, cls in zip(picks, classes):
        cls = int(cls)
        if stats["kept"][row]:
            title = f"class {cls}: {stats['area_before'][row]} → {stats['area_after'][row]} poses"
        else:
            reason = stats["reason"][row].replace("_", " ")
            title = f"class {cls}: {stats['area_before'][row]} poses\ndropped ({reason})"
        areas.append((title, before[cls], after[cls]))
    figs["visibility_regions"] = fg.png(visibility_thumbnails(grid, areas), dpi=90)
    parts.append(h.figure(figs["visibility_regions"], "visibility regions of some classes",
                          "Visibility regions of a few classes on the pose grid (like thesis Fig. 8.6): "
                          "kept classes of decreasing size, then the largest class dropped for each "
                          "reason."))
    if len(stats["kept"]) == 0:
        parts.append(h.note("No feature class reached the filter: no region can be formed from this "
                            "visibility data."))
    elif stats["kept"].sum() == 0:
        parts.append(h.note(f"Filtering removed every class ({len(stats['kept'])} before): no region "
                            "can be formed from this visibility data."))
    return h.Section("filtering", "Filtering", "".join(parts)), figs


def _decomposition_entries(data: ReportData, nodes: str = "poses") -> dict[str, dict]:
    """The metrics.json decomposition entries whose nodes are ``nodes`` (poses or views), by
    setting name."""
    out = {}
    for e in data.metrics.get("decomposition", []):
        if e.get("nodes", "poses") == nodes:
            suffix = VIEWS_SUFFIX if nodes == "views" else ""
            out[f"{e['algorithm']}_k{e['k']}_e{e['eps']}{suffix}"] = e
    return out


def _view_settings_block(data: ReportData) -> str:
    """The table of the view-level settings (no maps: a region of views is not a set of cells)."""
    entries = _decomposition_entries(data, "views")
    if not entries:
        return ""
    rows = []
    for s, e in sorted(entries.items(), key=lambda kv: (parse_setting(kv[0]), kv[0])):
        rows.append([s, e["algorithm"], e["k"], e["eps"], e.get("delta"), e.get("regions"),
                     e.get("mean_region_poses"), e.get("features_used"), e.get("coverage"), e.get("holes"),
                     e.get("largest_hole"), data.benchmarks.get(f"regions/{s}.tsv")])
    return (h.heading("View-level settings")
            + h.paragraph("View-level settings (regions.views) decompose the database images instead of "
                          "the poses: two views are neighbours when the robot gets from one to the other "
                          "by one grid step at the same heading or by turning in place to the next "
                          "heading, and every view of a region sees the region's k features, as a "
                          "single query image must. Counts (views per region, holes, delta) are in views.")
            + h.table(["setting", "algorithm", "k", "eps", "delta (views)", "regions", "mean views per region",
                       "features used", "coverage", "holes", "largest hole (views)", "seconds"], rows,
                      caption="View-level regions per setting"))


def _filtered_away(data: ReportData) -> str | None:
    """Why no pose sees any feature when filtering kept no class, else None."""
    f = data.metrics.get("filtering", {})
    if f.get("classes_after") != 0:
        return None
    dropped = ", ".join(f"{n} {r.replace('_', ' ')}" for r, n in sorted(f.get("dropped", {}).items()))
    if f.get("nothing_left"):  # the filter's own message, naming the setting to change
        return f"{f['nothing_left']}, so no pose sees any feature"
    return (f"filtering kept none of the {h.fmt(f.get('classes_before'))} classes"
            + (f" (dropped: {dropped})" if dropped else "") + ", so no pose sees any feature")


def _no_region_reason(k: int, eps: int, delta: int | None, coverable: int) -> str:
    """Why a setting has no region although some classes survived filtering."""
    if coverable == 0:
        ball = f" from every pose of its {eps}-neighbourhood" if eps else ""
        return f"no pose sees {k} filtered features{ball}: lower regions.k or regions.eps"
    poses = "1 pose is" if coverable == 1 else f"{coverable} poses are"
    return (f"{poses} k-coverable, but no candidate region covers more than delta = "
            f"{h.fmt(delta)} new poses (the hole rule): lower regions.delta")


def regions_section(data: ReportData) -> tuple[h.Section, Figures]:
    entries = _decomposition_entries(data)
    settings = sorted(set(entries) | set(data.regions), key=lambda s: (parse_setting(s), s))
    grid = data.grid()
    u = unique_poses(data.poses)
    vis = data.visibility_filtered
    world = None
    if vis is not None:
        index = np.searchsorted(u["pose"], np.asarray(vis.column("pose")))
        world, _ = visibility_world(data.adjacency(), np.c_[u["x"], u["y"]], index,
                                    np.asarray(vis.column("class")))
    rows, figs, maps = [], {}, []
    filtered_away = _filtered_away(data)
    for s in settings:
        algorithm, k, eps = parse_setting(s)
        e = entries.get(s, {})
        coverable = (k_coverable(world, k, eps) if world is not None and world.n_features
                     else np.zeros(len(u["pose"]), bool))
        seconds = data.benchmarks.get(f"regions/{s}.tsv")
        n_coverable = int(coverable.sum())
        rows.append([s, algorithm, k, eps, e.get("delta"), e.get("regions"),
                     THESIS_REGIONS.get((algorithm, k, eps)), e.get("mean_region_poses"),
                     e.get("features_used"), n_coverable, e.get("coverage"), e.get("holes"), e.get("largest_hole"), seconds])
        regions = region_poses(data.regions[s]) if s in data.regions else []
        title = (f"{algorithm}, k = {k}, eps = {eps}: {len(regions)} regions, "
                 f"{int(coverable.sum())} of {len(u['pose'])} poses k-coverable")
        figs[f"decomposition_{s}"] = fg.png(decomposition_map(grid, regions, coverable, title), dpi=90)
        if not regions and filtered_away:
            continue  # said once for all settings below; the map file is still written
        maps.append(h.heading(f"{algorithm}, k = {k}, eps = {eps}"))
        if not regions:
            maps.append(h.note(f"No region: {_no_region_reason(k, eps, e.get('delta'), n_coverable)}."))
            if not coverable.any():
                continue  # an empty map says nothing more
        maps.append(h.figure(figs[f"decomposition_{s}"], f"decomposition map {s}",
                             "Each region in its own colour (fill, outline and number; overlapping "
                             "regions blend), k-coverable poses shaded darker grey, red crosses at "
                             "k-coverable poses in no region; below, every region alone."))
    parts = [h.paragraph("The filtered visibility is covered with connected, possibly overlapping regions "
                         "in each of which every pose sees the same k features; with eps > 0 every "
                         "pose's eps-ball lies inside one region (thesis Ch. 5, Figs. 8.8–8.15). Coverage "
                         "is the share of k-coverable poses that are covered in this sense.")]
    if not settings:
        parts.append(h.note("No decomposition settings in metrics.json."))
    else:
        parts.append(h.table(
            ["setting", "algorithm", "k", "eps", "delta", "regions", "thesis regions",
             "mean poses per region", "features used", "k-coverable poses", "coverage", "holes",
             "largest hole", "seconds"], rows,
            caption="Regions per setting (thesis: the 6 m × 3 m lab, B.2 with delta 3)"))
        if all(not e.get("regions") for e in entries.values()):
            parts.append(h.note(
                f"No region can be formed in any setting: {filtered_away}." if filtered_away
                else "No region could be formed in any setting; each setting below says why."))
    return h.Section("regions", "Region decomposition", "".join(parts + [_view_settings_block(data)] + maps)), figs


def landmarks_section(data: ReportData) -> tuple[h.Section, Figures]:
    lm = data.metrics.get("landmarks", {})
    if not lm:
        return h.Section("landmarks", "Landmark database", h.note("No landmark metrics in metrics.json.")), {}
    rows = [[s, e.get("regions"), e.get("features"), (e.get("bytes") or 0) / 1024, e.get("full_keypoints"),
             (e.get("full_bytes") or 0) / 2**20, h.percent(e.get("feature_ratio")),
             h.percent(e.get("byte_ratio"))]
            for s, e in sorted(lm.items(), key=lambda kv: (parse_setting(kv[0]), kv[0]))]
    body = (h.paragraph("A landmark database stores, per region, its k landmark features with two model "
                        "views; the full feature set is every keypoint of features.parquet. Settings "
                        "ending in _views are view-level (their regions are sets of images).")
            + h.table(["setting", "regions", "landmark features", "database (KiB)", "all keypoints",
                       "features.parquet (MiB)", "features kept", "size ratio"], rows,
                      caption="Landmark database versus the full feature set"))
    return h.Section("landmarks", "Landmark database", body), {}


def times_block(benchmarks: dict[str, float]) -> tuple[str, Figures]:
    """Table and chart of the benchmarked jobs' seconds, grouped by stage and job."""
    groups = stage_times(benchmarks)
    figs = {"stage_times": fg.png(fg.stage_times([(g.stage, g.job, g.total_s) for g in groups]))}
    if not groups:
        return h.note("No benchmark files under data/<dataset>/benchmarks/."), figs
    rows = [[g.stage, g.job, g.jobs, g.total_s, g.max_s] for g in groups]
    total = sum(g.total_s for g in groups)
    rows.append(["all", "", sum(g.jobs for g in groups), total, None])
    body = (h.paragraph("Wall-clock seconds of every benchmarked job (the s column of Snakemake's "
                        "benchmark files); jobs of one rule run in parallel when cores allow, so their "
                        "sum is CPU-bound work and their maximum the longest single job. Rules without "
                        "a benchmark file are not listed.")
            + h.row(h.table(["stage", "job", "jobs", "seconds (sum)", "seconds (longest job)"], rows),
                    h.figure(figs["stage_times"], "seconds per stage", "Seconds per stage and job.")))
    return body, figs


def raw_metrics_section(data: ReportData) -> tuple[h.Section, Figures]:
    text = json.dumps(data.metrics, indent=1, sort_keys=True)
    return h.Section("metrics", "All metrics", h.details("metrics.json", text)), {}
