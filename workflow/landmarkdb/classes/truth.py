"""Ground-truth evaluation of the feature equivalence classes on rendered datasets.

Every keypoint is ray-cast with its image's true camera to the 3-D surface point it shows. Two
keypoints are *the same scene feature* when they lie on the same surface, their 3-D points are
within ``tolerance_m`` or, for large keypoints, within ``tolerance_rel`` times their mean metric
size (a blob 20 cm across is not located to 2 cm), their metric sizes (keypoint size times depth
over focal length) agree within the factor ``scale_ratio``, and their image orientations within
``angle_deg``. The
orientation test separates the extra keypoints OpenCV's SIFT creates at one location for each
strong gradient direction: they have different descriptors and are different image features
of one point, so a class that mixes them is not "one scene feature" in the thesis's sense.

Scores (SPEC §3.8 reports 1 wrong feature in 897 classes):

* purity: fraction of retained classes (seen from >= 2 poses) whose members are pairwise the
  same scene feature; ``wrong_image_features`` counts the members that disagree with the
  member agreeing with most others, and ``purity_majority`` is the fraction of classes with no
  such member (the thesis's count: a class of one feature whose detections drift a little along
  a chain of views is impure pairwise but has no wrong member).
* precision: of all pairs of keypoints put in one retained class, the fraction that are the
  same scene feature.
* recall: of all pairs of keypoints that are the same scene feature and come from different
  poses at graph distance <= eps (the pairs Algorithm 6.3 can relate), the fraction put in one
  retained class. Keypoints on repeated textures count too: excluding them costs recall.
* repeated textures: how many keypoints on a repeated design (a poster shown twice, a tiled
  floor) ended up in a retained class seen from >= 2 poses.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

import pyarrow as pa

from ..camera import Camera
from ..errors import InputError
from ..pose_graph import PositionGraph, graph_distances
from .equivalence import sorted_unique, unique_pairs
from .tables import feature_poses, pose_graph
from ..render.capture import camera_pose
from ..render.raycast import raycast
from ..render.scene import Scene
from ..thesis import MIN_POSES as THESIS_MIN_POSES

_CHUNK = 20_000  # query keypoints per step of the pair search (_near_pairs)


@dataclass(frozen=True)
class KeypointTruth:
    """Per keypoint: 3-D point (NaN if the ray hits nothing), surface (-1: none), texture
    element (-1: none), whether that element's design is repeated, metric scale (m)."""

    points: np.ndarray
    surface: np.ndarray
    element: np.ndarray
    repeated: np.ndarray
    metric_size: np.ndarray


@dataclass(frozen=True)
class Tolerances:
    """When two keypoints are the same scene feature (see the module docstring)."""

    tolerance_m: float
    tolerance_rel: float
    scale_ratio: float
    angle_deg: float

    @classmethod
    def from_config(cls, cfg: Mapping) -> Tolerances:
        return cls(float(cfg["tolerance_m"]), float(cfg["tolerance_rel"]), float(cfg["scale_ratio"]),
                   float(cfg["angle_deg"]))


def keypoint_truth(scene: Scene, camera: Camera, feature_image: np.ndarray, uv: np.ndarray,
                   size: np.ndarray, cameras: Mapping[str, tuple[np.ndarray, np.ndarray]]
                   ) -> KeypointTruth:
    """Ray-cast every keypoint (pixel ``uv``, OpenCV convention) with its image's true pose.

    cameras: image name -> (R, t) of cam_from_world.
    """
    n = len(feature_image)
    points = np.full((n, 3), np.nan)
    surface = np.full(n, -1, dtype=np.int32)
    depth = np.full(n, np.nan)
    names, inverse = np.unique(feature_image, return_inverse=True)
    for k, name in enumerate(names):
        rows = np.flatnonzero(inverse == k)
        R, t = cameras[name]
        points[rows], surface[rows], depth[rows] = raycast(scene, camera, R, t, uv[rows])
    element, repeated = scene.texture_labels(surface, np.nan_to_num(points))
    element = np.where(surface < 0, -1, element)
    repeated &= surface >= 0
    metric_size = np.asarray(size, np.float64) * depth / camera.fx
    return KeypointTruth(points, surface, element, repeated, metric_size)


def same_feature(truth: KeypointTruth, angle: np.ndarray, i: np.ndarray, j: np.ndarray,
                 tol: Tolerances) -> np.ndarray:
    """Whether keypoints i[k] and j[k] are the same scene feature (elementwise)."""
    hit = (truth.surface[i] >= 0) & (truth.surface[i] == truth.surface[j])
    s_i, s_j = truth.metric_size[i], truth.metric_size[j]
    with np.errstate(invalid="ignore"):
        radius = np.maximum(tol.tolerance_m, tol.tolerance_rel * (s_i + s_j) / 2)
        close = np.linalg.norm(truth.points[i] - truth.points[j], axis=1) <= radius
        scale = np.maximum(s_i, s_j) <= tol.scale_ratio * np.minimum(s_i, s_j)
    turn = np.abs((np.asarray(angle)[i] - np.asarray(angle)[j] + 180.0) % 360.0 - 180.0)
    return hit & close & scale & (turn <= tol.angle_deg)


def _class_members(class_id: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(order, starts, sizes): features of retained class c are order[starts[c]:starts[c]+sizes[c]]."""
    keep = np.flatnonzero(class_id >= 0)
    order = keep[np.argsort(class_id[keep], kind="stable")]
    sizes = np.bincount(class_id[keep], minlength=int(class_id.max(initial=-1)) + 1)
    starts = np.cumsum(sizes) - sizes
    return order, starts, sizes


def _pairs_in_groups(starts: np.ndarray, sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All unordered position pairs (p, q), p < q, inside each group; and each pair's group."""
    p, q, g = [np.empty(0, np.int64)], [np.empty(0, np.int64)], [np.empty(0, np.int64)]
    for n in np.unique(sizes[sizes >= 2]):
        groups = np.flatnonzero(sizes == n)
        a, b = np.triu_indices(n, 1)
        p.append((starts[groups, None] + a).ravel())
        q.append((starts[groups, None] + b).ravel())
        g.append(np.repeat(groups, len(a)))
    return np.concatenate(p), np.concatenate(q), np.concatenate(g)


def _near_pairs(truth: KeypointTruth, tol: Tolerances,
                keep: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                chunk: int = _CHUNK) -> tuple[np.ndarray, np.ndarray]:
    """A superset of the keypoint pairs close enough to be one scene feature (i < j), sorted.

    All pairs within tolerance_m, plus, among keypoints large enough for the relative tolerance
    to matter, the pairs within tolerance_rel times the size of either (which bounds the radius
    of the pair, tolerance_rel times the mean size). ``keep(i, j)`` (a mask), when given, is
    applied while the pairs are found, ``chunk`` query keypoints at a time: a point seen from
    many poses gives pairs quadratic in its views, most of them farther apart than eps, so
    memory stays bounded by the pairs kept.
    """
    ok = np.flatnonzero(truth.surface >= 0)
    size = truth.metric_size
    # a pair's radius exceeds tolerance_m only if its mean size does, so both sizes exceed `floor`
    floor = 2 * tol.tolerance_m / max(tol.tolerance_rel, 1e-12) / (1 + tol.scale_ratio)
    big = ok[size[ok] >= floor] if tol.tolerance_rel > 0 else ok[:0]
    codes = []

    def add(a: np.ndarray, b: np.ndarray) -> None:
        a, b = np.minimum(a, b), np.maximum(a, b)
        mask = a != b
        if keep is not None:
            mask &= keep(a, b)
        codes.append(a[mask] * len(size) + b[mask])

    tree = cKDTree(truth.points[ok])
    for start in range(0, len(ok), chunk):
        rows = ok[start:start + chunk]
        near = cKDTree(truth.points[rows]).sparse_distance_matrix(tree, tol.tolerance_m, output_type="ndarray")
        add(rows[near["i"]], ok[near["j"]])
    if len(big) > 1:
        tree, radius = cKDTree(truth.points[big]), tol.tolerance_rel * size[big]
        for start in range(0, len(big), chunk):
            rows = np.arange(start, min(start + chunk, len(big)))
            hits = tree.query_ball_point(truth.points[big[rows]], radius[rows])
            lens = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
            add(big[np.repeat(rows, lens)],
                big[np.fromiter((k for h in hits for k in h), dtype=np.int64, count=int(lens.sum()))])
    code, _ = sorted_unique(np.concatenate(codes) if codes else np.zeros(0, np.int64))
    return code // len(size), code % len(size)


def true_pairs(truth: KeypointTruth, angle: np.ndarray, feature_pose: np.ndarray,
               pose_distance: np.ndarray, eps: int, tol: Tolerances) -> tuple[np.ndarray, np.ndarray]:
    """All keypoint pairs (i < j) that are the same scene feature, from different poses within eps.

    pose_distance: (n_poses, n_poses) hop distances (-1 beyond eps or unreachable).
    """
    def within_eps(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        d = pose_distance[feature_pose[i], feature_pose[j]]
        return (d >= 1) & (d <= eps)

    i, j = _near_pairs(truth, tol, within_eps)
    same = same_feature(truth, angle, i, j, tol)
    i, j = i[same], j[same]
    return np.minimum(i, j), np.maximum(i, j)


def evaluate(truth: KeypointTruth, angle: np.ndarray, feature_pose: np.ndarray, class_id: np.ndarray,
             same_pairs: tuple[np.ndarray, np.ndarray], tol: Tolerances) -> dict:
    """Purity, pairwise precision and recall, and survivors on repeated textures (module doc).

    same_pairs: the pairs recall is measured on, from :func:`true_pairs` (they do not depend on
    the classes, so a sweep over parameters computes them once).
    """
    feature_pose = np.asarray(feature_pose, dtype=np.int64)
    order, starts, sizes = _class_members(class_id)
    n_classes = len(sizes)
    poses_per_class = np.zeros(n_classes, dtype=np.int64)
    if n_classes:
        cls, _, _ = unique_pairs(class_id[order], feature_pose[order])
        poses_per_class = np.bincount(cls, minlength=n_classes)
    p, q, group = _pairs_in_groups(starts, sizes)
    fi, fj = order[p], order[q]
    good = same_feature(truth, angle, fi, fj, tol)

    # purity: a class is pure iff all its pairs agree; wrong members: disagree with the best member
    bad_pairs = np.bincount(group[~good], minlength=n_classes)
    multi = poses_per_class >= 2
    big = poses_per_class >= THESIS_MIN_POSES
    agree = np.zeros(len(order), dtype=np.int64)  # per position in `order`: agreeing partners
    np.add.at(agree, p[good], 1)
    np.add.at(agree, q[good], 1)
    wrong = 0
    majority_pure = multi & (bad_pairs == 0)
    for c in np.flatnonzero(bad_pairs > 0):
        s, n = starts[c], sizes[c]
        best = s + int(np.argmax(agree[s:s + n]))
        others = order[s:s + n]
        ok = same_feature(truth, angle, np.full(n, order[best]), others, tol)
        ok[best - s] = True
        wrong += int(np.count_nonzero(~ok))
        majority_pure[c] = multi[c] and ok.all()

    # recall over the pairs Algorithm 6.3 can relate
    ti, tj = same_pairs
    found = (class_id[ti] >= 0) & (class_id[ti] == class_id[tj])

    in_multi = np.zeros(len(class_id), dtype=bool)
    in_multi[order] = multi[class_id[order]]
    on_repeated = truth.repeated
    rep_classes = np.unique(class_id[in_multi & on_repeated])
    return {
        "truth_classes_evaluated": int(np.count_nonzero(multi)),
        "purity": _ratio(np.count_nonzero(multi & (bad_pairs == 0)), np.count_nonzero(multi)),
        "truth_classes_evaluated_min16_poses": int(np.count_nonzero(big)),
        "purity_min16_poses": _ratio(np.count_nonzero(big & (bad_pairs == 0)), np.count_nonzero(big)),
        "purity_majority": _ratio(np.count_nonzero(majority_pure), np.count_nonzero(multi)),
        "impure_classes": int(np.count_nonzero(multi & (bad_pairs > 0))),
        "wrong_image_features": wrong,
        "pairwise_precision": _ratio(np.count_nonzero(good), len(good)),
        "pairwise_recall": _ratio(np.count_nonzero(found), len(found)),
        "true_pairs_within_eps": int(len(found)),
        "keypoints_without_surface": int(np.count_nonzero(truth.surface < 0)),
        "keypoints_on_repeated_textures": int(np.count_nonzero(on_repeated)),
        "repeated_texture_keypoints_retained": int(np.count_nonzero(in_multi & on_repeated)),
        "repeated_texture_classes_retained": int(len(rep_classes)),
    }


def _ratio(num: int, den: int) -> float | None:
    return float(num) / float(den) if den else None


def score_dataset(scene: Scene, camera: Camera, cameras: pa.Table, poses: pa.Table, features: pa.Table,
                  class_ids: Mapping[str, np.ndarray], tol: Tolerances, eps: int, connectivity: int,
                  graph: PositionGraph | None = None, *, features_source: str = "features.parquet",
                  cameras_source: str = "gt/cameras.parquet") -> dict[str, dict]:
    """:func:`evaluate` of each labelling in ``class_ids`` (name -> class id per row of
    ``features``, -1 for none) on a rendered dataset: ``cameras`` holds the true camera of every
    image, ``poses`` the poses table and its pose graph (``connectivity``, ``graph``)."""
    _, adjacency = pose_graph(poses, connectivity, graph)
    image = features.column("image").to_numpy(zero_copy_only=False)
    feature_pose = feature_poses(image, poses, features_source)
    cam_poses = {name: camera_pose(cameras, row) for row, name in enumerate(cameras.column("image").to_pylist())}
    missing = set(np.unique(image)) - set(cam_poses)
    if missing:
        raise InputError(cameras_source, f"no true camera for {len(missing)} image(s), e.g. {min(missing)!r}")
    uv = np.c_[features.column("x"), features.column("y")]
    truth = keypoint_truth(scene, camera, image, uv, np.asarray(features.column("size")), cam_poses)
    angle = np.asarray(features.column("angle"))
    same = true_pairs(truth, angle, feature_pose, graph_distances(adjacency, limit=eps), eps, tol)
    return {name: evaluate(truth, angle, feature_pose, ids, same, tol) for name, ids in class_ids.items()}
