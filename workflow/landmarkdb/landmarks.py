"""The landmark database: per region, its k features and two model views (thesis §7.3).

For every region: the k landmark classes, each with one representative descriptor (the member
descriptor closest to the class mean: a real SIFT vector, robust to outliers), and two model views
— the two images of the region (of its poses, or its own images for a view-level setting) in
which all k features are visible whose poses are farthest apart
(SPEC U12 leaves "extremes" open; farthest apart gives the widest baseline for localisation). A
region without two such images falls back to the images that see most of its k features. Each
view row holds the features' pixel positions in that image (null where it does not see one) and
the view's fitted pose: null, never NaN, where the fit did not register that image, with the
fit's reason in ``pose_unregistered_reason``.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from .dataset import unique_poses
from .features import DESCRIPTOR_SIZE, FEATURES_SCHEMA, descriptors

LANDMARKS_SCHEMA = pa.schema([
    ("region", pa.int32()),
    ("view", pa.int8()),
    ("image", pa.string()),
    ("pose", pa.int32()),
    ("feature", pa.int32()),
    ("x", pa.float32()),
    ("y", pa.float32()),
    ("descriptor", pa.list_(pa.uint8(), DESCRIPTOR_SIZE)),
    ("qw_cam_from_world", pa.float64()),
    ("qx_cam_from_world", pa.float64()),
    ("qy_cam_from_world", pa.float64()),
    ("qz_cam_from_world", pa.float64()),
    ("center_x", pa.float64()),
    ("center_y", pa.float64()),
    ("center_z", pa.float64()),
    ("pose_unregistered_reason", pa.string()),
])
_POSE_COLS = LANDMARKS_SCHEMA.names[8:15]


# localization/members.parquet (:func:`observations`): retained class members with their keypoints
OBSERVATIONS_SCHEMA = pa.schema([("image", pa.string()), ("pose", pa.int32()), ("class", pa.int32()),
                                 FEATURES_SCHEMA.field("x"), FEATURES_SCHEMA.field("y"),
                                 FEATURES_SCHEMA.field("descriptor")])


def member_rows(classes: pa.Table, features: pa.Table) -> tuple[pa.Table, np.ndarray, np.ndarray]:
    """The retained class members, their order by (class, image, keypoint), and their rows of
    ``features`` in that order.

    Features hold keypoints 0..n-1 of each image in consecutive rows, so a member's row is the
    first row of its image plus its keypoint index.
    """
    kept = classes.filter(pc.is_valid(classes.column("class")))
    f_image = features.column("image").to_numpy(zero_copy_only=False)
    names, first = np.unique(f_image, return_index=True)
    start = dict(zip(names.tolist(), first.tolist()))
    image = kept.column("image").to_pylist()
    rows = np.array([start[i] for i in image], np.int64) + np.asarray(kept.column("keypoint"), np.int64)
    order = np.lexsort((np.asarray(kept.column("keypoint")), np.array(image, dtype=object).astype(str),
                        np.asarray(kept.column("class"))))
    return kept, order, rows[order]


def observations(classes: pa.Table, features: pa.Table) -> pa.Table:
    """Retained class members with their keypoints: image, pose, class, x, y, descriptor."""
    kept, order, rows = member_rows(classes, features)
    image = kept.column("image").to_pylist()
    return pa.table({
        "image": pa.array(np.array(image, dtype=object)[order].tolist(), pa.string()),
        "pose": kept.column("pose").take(order),
        "class": kept.column("class").take(order),
        "x": features.column("x").take(rows),
        "y": features.column("y").take(rows),
        "descriptor": features.column("descriptor").take(rows),
    })


def representative(desc: np.ndarray) -> np.ndarray:
    """The member descriptor closest (L2) to the members' mean."""
    d = desc.astype(np.float32)
    return desc[int(np.argmin(((d - d.mean(axis=0)) ** 2).sum(axis=1)))]


def _views(images: np.ndarray, counts: np.ndarray, xy: np.ndarray) -> list[int]:
    """Indices of the two images seeing most features (all k if possible), farthest apart."""
    best = np.flatnonzero(counts == counts.max())
    if len(best) == 1:
        return [int(best[0])]
    d = np.linalg.norm(xy[best][:, None] - xy[best][None], axis=2)
    i, j = np.unravel_index(int(np.argmax(d)), d.shape)  # first maximum: deterministic
    return sorted([int(best[i]), int(best[j])])


def landmark_database(regions: pa.Table, classes: pa.Table, features: pa.Table, poses: pa.Table,
                      fitted: pa.Table, method: str) -> pa.Table:
    """The landmark database of one decomposition (:func:`build`): its regions table, the
    classes and features tables (:func:`observations`), the poses table (nominal pose
    positions) and poses.parquet, of which the poses of ``method`` are the views'."""
    up = unique_poses(poses)
    pose_xy = {int(p): (float(x), float(y)) for p, x, y in zip(up["pose"], up["x"], up["y"])}
    return build(regions, observations(classes, features), pose_xy,
                 fitted.filter(pc.equal(fitted.column("method"), method)))


def build(regions: pa.Table, obs: pa.Table, pose_xy: dict[int, tuple[float, float]],
          fitted: pa.Table) -> pa.Table:
    """The landmark database of one decomposition (rows: region x view x feature). A regions
    table with an ``image`` column (a view-level setting) gives each region's images, whose
    model views are chosen among them; else its ``pose`` column gives the region's poses, all of
    whose images are candidates."""
    obs_class = np.asarray(obs.column("class"))
    obs_image = obs.column("image").to_numpy(zero_copy_only=False)
    obs_pose = np.asarray(obs.column("pose"))
    obs_xy = np.c_[np.asarray(obs.column("x")), np.asarray(obs.column("y"))]
    obs_desc = descriptors(obs)
    fitted_by_image = {img: i for i, img in enumerate(fitted.column("image").to_pylist())}
    fitted_pose = {c: fitted.column(c).to_pylist() for c in _POSE_COLS}
    fitted_ok = fitted.column("registered").to_pylist()
    fitted_reason = (fitted.column("unregistered_reason").to_pylist()
                     if "unregistered_reason" in fitted.column_names else [None] * len(fitted_ok))

    reg_id = np.asarray(regions.column("region"))
    by_image = "image" in regions.column_names  # a view-level setting: its regions are images
    reg_node = (regions.column("image").to_numpy(zero_copy_only=False) if by_image
                else np.asarray(regions.column("pose")))
    obs_node = obs_image if by_image else obs_pose
    reg_feats = regions.column("features").to_pylist()
    rows: dict[str, list] = {name: [] for name in LANDMARKS_SCHEMA.names}
    rep_cache: dict[int, np.ndarray] = {}
    for r in np.unique(reg_id):
        at = reg_id == r
        feats = np.array(reg_feats[int(np.flatnonzero(at)[0])], dtype=np.int64)
        sel = np.isin(obs_class, feats) & np.isin(obs_node, reg_node[at])
        images, inverse = np.unique(obs_image[sel], return_inverse=True)
        if len(images) == 0:
            continue
        counts = np.bincount(inverse, minlength=len(images))
        image_pose = np.zeros(len(images), np.int64)
        image_pose[inverse] = obs_pose[sel]
        xy = np.array([pose_xy[int(p)] for p in image_pose])
        for view, v in enumerate(_views(images, counts, xy)):
            in_view = sel & (obs_image == images[v])
            for f in feats:
                if int(f) not in rep_cache:
                    rep_cache[int(f)] = representative(obs_desc[obs_class == f])
                hit = np.flatnonzero(in_view & (obs_class == f))
                rows["region"].append(int(r))
                rows["view"].append(view)
                rows["image"].append(str(images[v]))
                rows["pose"].append(int(image_pose[v]))
                rows["feature"].append(int(f))
                rows["x"].append(float(obs_xy[hit[0], 0]) if len(hit) else None)
                rows["y"].append(float(obs_xy[hit[0], 1]) if len(hit) else None)
                rows["descriptor"].append(rep_cache[int(f)])
                k = fitted_by_image.get(str(images[v]))
                ok = k is not None and fitted_ok[k]
                for c in _POSE_COLS:
                    rows[c].append(fitted_pose[c][k] if ok else None)
                rows["pose_unregistered_reason"].append(
                    None if ok else (fitted_reason[k] or "not registered") if k is not None
                    else "no fitted pose")
    desc = np.array(rows.pop("descriptor"), np.uint8).reshape(-1, DESCRIPTOR_SIZE)
    cols = {name: pa.array(vals, LANDMARKS_SCHEMA.field(name).type) for name, vals in rows.items()}
    cols["descriptor"] = pa.FixedSizeListArray.from_arrays(pa.array(desc.reshape(-1), pa.uint8()),
                                                           DESCRIPTOR_SIZE)
    return pa.table({name: cols[name] for name in LANDMARKS_SCHEMA.names}, schema=LANDMARKS_SCHEMA)


def landmarks_metrics(table: pa.Table, size_bytes: int, full_keypoints: int, full_bytes: int) -> dict:
    """The "landmarks" metrics of one setting's database ``table`` (LANDMARKS_SCHEMA) of
    ``size_bytes`` on disk, against the full features table: regions, distinct features, bytes and
    their ratios, and the model views without a fitted pose."""
    n_features = len(np.unique(np.asarray(table.column("feature")))) if table.num_rows else 0
    entry = {"regions": len(np.unique(np.asarray(table.column("region")))) if table.num_rows else 0,
             "features": n_features, "bytes": size_bytes,
             "full_keypoints": full_keypoints, "full_bytes": full_bytes,
             "feature_ratio": n_features / full_keypoints if full_keypoints else None,
             "byte_ratio": size_bytes / full_bytes if full_bytes else None}
    unposed = table.filter(pc.is_valid(table.column("pose_unregistered_reason")))
    entry["views_without_pose"] = len(set(unposed.column("image").to_pylist()))
    return entry
