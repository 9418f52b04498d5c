"""Pairwise motion between images from their correspondences ([D0] Alg. 6.1, SPEC §3.1).

Correspondences: two keypoints of images a and b correspond when they belong to the same
feature class (``class_correspondences``; ``image_matching`` adds descriptor matches). A class
seen more than once in one image is ambiguous there and gives that image no correspondence.
Candidate pairs are images of different poses with at least m correspondences;
``max_partners`` > 0 keeps, for each image, only the partners with which it has the most
(a pair stays when it is among the best of either image, ``select_pairs``), which bounds the
work the way a retrieval step does, using nothing but the images.

Motion: a robust essential matrix (OpenCV USAC: MAGSAC++ or the "accurate" preset, both with
local optimisation; plain RANSAC is several times less accurate), decomposed with the cheirality
test into R^(ab) = cam_b_from_cam_a and the unit translation t^(ab) (X_b = R^(ab) X_a + t^(ab),
SPEC §3.2). Inliers are the correspondences that pass both the RANSAC threshold and the
cheirality test.

Planar scenes: a view of one wall is a plane, where the essential matrix is ill conditioned
(on the rendered room, pairs looking at a bare wall had 1–5° median rotation errors from E
alone). When a homography explains nearly as many matches, its decompositions that pass the
cheirality test (usually two, which no test on the pair alone tells apart) are added as further
motion hypotheses of the pair, and the rotation fit keeps, per pair, the hypothesis that agrees
with the other pairs (``rotation_fit``, argument ``group``).

Weight (SPEC §3.6, [U8] resolved): w = ρ · n_in / (σ² + σ₀²), with ρ the inlier fraction, n_in
the inlier count and σ the RMS Sampson residual of the inliers in pixels. ρ / (σ² + σ₀²) is
SPEC's default; the factor n_in makes w proportional to the inverse variance of the estimate,
which falls as σ² / n_in, so a pair with 300 inliers outweighs one with 30 at equal residuals.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import cv2
import numpy as np
import pycolmap
import scipy.sparse as sp

from .. import quaternion as quat

METHODS = {"magsac": cv2.USAC_MAGSAC, "accurate": cv2.USAC_ACCURATE}


@dataclass(frozen=True)
class Correspondences:
    """Candidate image pairs and their class correspondences (ragged, by pair).

    a, b:        (p,) image indices, a < b, of different poses.
    ptr:         (p + 1,) offsets into keypoint_a / keypoint_b.
    keypoint_a:  keypoint indices in image a; keypoint_b the corresponding ones in image b.
    """

    a: np.ndarray
    b: np.ndarray
    ptr: np.ndarray
    keypoint_a: np.ndarray
    keypoint_b: np.ndarray

    def __len__(self) -> int:
        return len(self.a)

    def matches(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        sl = slice(self.ptr[k], self.ptr[k + 1])
        return self.keypoint_a[sl], self.keypoint_b[sl]


def class_correspondences(image: np.ndarray, keypoint: np.ndarray, klass: np.ndarray,
                          pose_of_image: np.ndarray, min_shared: int,
                          max_partners: int) -> Correspondences:
    """Pairs of images of different poses sharing >= min_shared unambiguous classes.

    image, keypoint, klass: one row per classified keypoint (klass < 0: excluded, ignored).
    pose_of_image: (n_images,) pose index of every image.
    """
    if min_shared < 5:
        raise ValueError("an essential matrix needs at least 5 correspondences (min_shared >= 5)")
    n = len(pose_of_image)
    ok = klass >= 0
    image, keypoint, klass = image[ok], keypoint[ok], klass[ok]
    key = image.astype(np.int64) * (int(klass.max(initial=0)) + 1) + klass
    _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    single = counts[inv] == 1
    image, keypoint, klass = image[single], keypoint[single], klass[single]
    n_classes = int(klass.max(initial=-1)) + 1
    B = sp.csr_array((keypoint.astype(np.int64) + 1, (image, klass)), shape=(n, n_classes))
    B.sort_indices()
    ones = B.astype(bool).astype(np.int32)
    C = sp.triu(ones @ ones.T, k=1).tocoo()
    a, b, shared = C.row.astype(np.int64), C.col.astype(np.int64), C.data
    sel = (shared >= min_shared) & (pose_of_image[a] != pose_of_image[b])
    a, b, shared = a[sel], b[sel], shared[sel]
    if max_partners > 0 and len(a):
        keep = _top_partners(n, a, b, shared, max_partners)
        a, b, shared = a[keep], b[keep], shared[keep]
    order = np.lexsort((b, a))
    a, b = a[order], b[order]
    kps_a, kps_b = [], []
    for x, y in zip(a.tolist(), b.tolist()):
        ra, rb = slice(B.indptr[x], B.indptr[x + 1]), slice(B.indptr[y], B.indptr[y + 1])
        _, ia, ib = np.intersect1d(B.indices[ra], B.indices[rb], assume_unique=True,
                                   return_indices=True)
        kps_a.append(B.data[ra][ia] - 1)
        kps_b.append(B.data[rb][ib] - 1)
    ptr = np.zeros(len(a) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(k) for k in kps_a])
    cat = (lambda ks: np.concatenate(ks).astype(np.int32) if ks else np.zeros(0, np.int32))
    return Correspondences(a, b, ptr, cat(kps_a), cat(kps_b))


def select_pairs(corr: Correspondences, n_images: int, min_matches: int,
                 max_partners: int) -> Correspondences:
    """The pairs with >= min_matches correspondences; ``max_partners`` > 0 keeps, of those, the
    pairs that are among the max_partners with most correspondences of either image."""
    count = np.diff(corr.ptr)
    keep = count >= min_matches
    if max_partners > 0 and keep.any():
        idx = np.flatnonzero(keep)
        keep[idx] = _top_partners(n_images, corr.a[idx], corr.b[idx], count[idx], max_partners)
    rows = np.repeat(keep, count)
    ptr = np.zeros(int(keep.sum()) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(count[keep])
    return Correspondences(corr.a[keep], corr.b[keep], ptr, corr.keypoint_a[rows],
                           corr.keypoint_b[rows])


def _top_partners(n: int, a: np.ndarray, b: np.ndarray, shared: np.ndarray,
                  k: int) -> np.ndarray:
    """Mask of pairs that are among the k best partners (most shared classes) of a or of b."""
    ends = np.concatenate([a, b])
    score = np.concatenate([shared, shared])
    idx = np.tile(np.arange(len(a)), 2)
    order = np.lexsort((idx, -score, ends))
    ends_sorted = ends[order]
    start = np.searchsorted(ends_sorted, np.arange(n))
    rank = np.arange(len(order)) - start[ends_sorted]
    keep = np.zeros(len(a), dtype=bool)
    keep[idx[order][rank < k]] = True
    return keep


@dataclass(frozen=True)
class PairMotion:
    """Motion hypotheses of one pair (X_b = R X_a + t, unit t), the essential matrix's first.

    R: (h, 3, 3); t: (h, 3); model: (h,) 0 = essential matrix, 1 = homography decomposition;
    inlier: mask over the pair's matches (the essential matrix's inliers); rms_sampson_px: their
    RMS Sampson residual.
    """

    R: np.ndarray
    t: np.ndarray
    model: np.ndarray
    inlier: np.ndarray
    rms_sampson_px: float


ESSENTIAL, HOMOGRAPHY = 0, 1


def estimate_motion(x_a: np.ndarray, x_b: np.ndarray, K: np.ndarray, *, method: str,
                    threshold_px: float, confidence: float, max_iters: int,
                    homography_ratio: float) -> PairMotion | None:
    """Robust essential matrix, plus homography hypotheses when the scene looks planar.

    A homography fitted to the same matches with at least ``homography_ratio`` times the
    essential matrix's inliers means a (nearly) planar scene, where the essential matrix is ill
    conditioned. Its decompositions that put the points in front of both cameras (usually two,
    which cheirality cannot tell apart) are added as hypotheses; the rotation fit keeps the one
    that agrees with the other pairs. None when no essential matrix has >= 5 inliers.
    """
    if len(x_a) < 5:
        return None
    x_a = np.ascontiguousarray(x_a, dtype=np.float64)
    x_b = np.ascontiguousarray(x_b, dtype=np.float64)
    E, mask = cv2.findEssentialMat(x_a, x_b, K, method=METHODS[method], prob=confidence,
                                   threshold=threshold_px, maxIters=max_iters)
    if E is None or E.shape[0] < 3 or mask is None:
        return None
    E = E[:3]
    Kinv = np.linalg.inv(K)
    R, t, inlier = _cheiral_decomposition(E, x_a @ Kinv[:2, :2].T + Kinv[:2, 2],
                                          x_b @ Kinv[:2, :2].T + Kinv[:2, 2], mask.ravel() > 0)
    if inlier.sum() < 5:
        return None
    F = Kinv.T @ E @ Kinv
    sq = np.asarray(pycolmap.compute_squared_sampson_error(x_a[inlier], x_b[inlier], F))
    Rs, ts = [R], [t.ravel() / np.linalg.norm(t)]
    for Rh, th in _homography_poses(x_a, x_b, K, method, threshold_px, confidence, max_iters,
                                    homography_ratio * inlier.sum()):
        Rs.append(Rh)
        ts.append(th)
    model = np.r_[ESSENTIAL, np.full(len(Rs) - 1, HOMOGRAPHY)]
    return PairMotion(np.stack(Rs), np.stack(ts), model, inlier, float(np.sqrt(np.mean(sq))))


def _cheiral_decomposition(E: np.ndarray, n_a: np.ndarray, n_b: np.ndarray, inlier: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The factorisation (R, t) of E (of cv2.decomposeEssentialMat's four) that puts the most
    inliers in front of both cameras, and those inliers (the cheirality test).

    n_a, n_b (m, 2) normalised image coordinates. The depths of a point solve
    λ_a R x_a − λ_b x_b = −t in the least-squares sense (2 × 2 normal equations per point).
    This is cv2.recoverPose's test, vectorised: recoverPose triangulates every point four times
    and took longer than the essential matrix itself (~1.6 ms for 200 points).
    """
    R1, R2, t = cv2.decomposeEssentialMat(E)
    t = t.ravel()
    xa = np.c_[n_a, np.ones(len(n_a))]
    xb = np.c_[n_b, np.ones(len(n_b))]
    best = None
    for R, tt in ((R1, t), (R1, -t), (R2, t), (R2, -t)):
        ra = xa @ R.T
        a11, a12, a22 = (ra * ra).sum(1), -(ra * xb).sum(1), (xb * xb).sum(1)
        b1, b2 = -ra @ tt, xb @ tt
        det = a11 * a22 - a12 * a12
        front = inlier & ((a22 * b1 - a12 * b2) * det > 0) & ((a11 * b2 - a12 * b1) * det > 0)
        if best is None or front.sum() > best[2].sum():
            best = (R, tt, front)
    return best


def _homography_poses(x_a: np.ndarray, x_b: np.ndarray, K: np.ndarray, method: str,
                      threshold_px: float, confidence: float, max_iters: int,
                      min_inliers: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(R, unit t) of the homography decompositions with the points in front of both cameras.

    Same robust estimator as the essential matrix: OpenCV's fast USAC preset took ~30 % less
    time on room but made the fitted rotations worse (0.19° against 0.16° median).
    """
    H, mask = cv2.findHomography(x_a, x_b, METHODS[method], threshold_px, maxIters=max_iters,
                                 confidence=confidence)
    if H is None or mask is None or mask.sum() < max(min_inliers, 4):
        return []
    _, Rs, ts, ns = cv2.decomposeHomographyMat(H, K)
    inl = mask.ravel() > 0
    na = cv2.undistortPoints(x_a[inl].reshape(-1, 1, 2), K, None).astype(np.float32)
    nb = cv2.undistortPoints(x_b[inl].reshape(-1, 1, 2), K, None).astype(np.float32)
    visible = cv2.filterHomographyDecompByVisibleRefpoints(Rs, ns, na, nb)
    out = []
    for k in ([] if visible is None else visible.ravel().tolist()):
        t = ts[k].ravel()
        norm = np.linalg.norm(t)
        if norm > 0:
            out.append((Rs[k], t / norm))
    return out


def pair_weight(inlier_ratio: np.ndarray, inliers: np.ndarray, rms_px: np.ndarray,
                sigma0_px: float) -> np.ndarray:
    """w = ρ · n_in / (σ² + σ₀²) (module docstring)."""
    return inlier_ratio * inliers / (rms_px**2 + sigma0_px**2)


@dataclass(frozen=True)
class PairEstimates:
    """Per candidate pair its quality, per hypothesis its motion.

    Per pair (p,): inlier (ragged like the correspondences), inliers, inlier_ratio,
    rms_sampson_px, weight (0 = estimation failed). Per hypothesis (h,): pair (index),
    model (ESSENTIAL or HOMOGRAPHY), q_b_from_a (h, 4) w-first quaternion of R^(ab), t_b_from_a
    (h, 3) unit. A failed pair has one hypothesis with NaN motion, so every pair has a row.
    """

    inlier: np.ndarray
    inliers: np.ndarray
    inlier_ratio: np.ndarray
    rms_sampson_px: np.ndarray
    weight: np.ndarray
    pair: np.ndarray
    model: np.ndarray
    q_b_from_a: np.ndarray
    t_b_from_a: np.ndarray

    def hypotheses(self, corr: Correspondences) -> dict[str, np.ndarray]:
        """Per hypothesis a, b (image indices), pair, homography, q_b_from_a, t_b_from_a and its
        pair's weight: what ``pose_fit.fit_poses`` takes (as ``read_pairs`` gives it)."""
        return dict(a=corr.a[self.pair], b=corr.b[self.pair], pair=self.pair,
                    homography=self.model == HOMOGRAPHY, q_b_from_a=self.q_b_from_a,
                    t_b_from_a=self.t_b_from_a, weight=self.weight[self.pair])


def estimate_pairs(corr: Correspondences, xy: list[np.ndarray], K: np.ndarray, *, method: str,
                   threshold_px: float, confidence: float, max_iters: int, sigma0_px: float,
                   homography_ratio: float, threads: int = 1) -> PairEstimates:
    """Estimate every candidate pair (OpenCV releases the GIL, so threads run in parallel).

    xy[i]: (N_i, 2) keypoint pixel positions of image i (OpenCV convention).
    """
    p = len(corr)

    def one(k: int) -> PairMotion | None:
        ka, kb = corr.matches(k)
        return estimate_motion(xy[corr.a[k]][ka], xy[corr.b[k]][kb], K, method=method,
                               threshold_px=threshold_px, confidence=confidence,
                               max_iters=max_iters, homography_ratio=homography_ratio)

    cv_threads = cv2.getNumThreads()
    cv2.setNumThreads(1)  # parallel over pairs instead: OpenCV's own threads would oversubscribe
    try:
        with ThreadPoolExecutor(max(1, threads)) as pool:
            results = list(pool.map(one, range(p)))
    finally:
        cv2.setNumThreads(cv_threads)
    inlier = np.zeros(corr.ptr[-1], dtype=bool)
    rms = np.full(p, np.nan)
    pair, model, R, t = [], [], [], []
    for k, m in enumerate(results):
        if m is None:
            pair.append(np.array([k]))
            model.append(np.array([ESSENTIAL]))
            R.append(np.full((1, 3, 3), np.nan))
            t.append(np.full((1, 3), np.nan))
            continue
        inlier[corr.ptr[k]:corr.ptr[k + 1]] = m.inlier
        rms[k] = m.rms_sampson_px
        pair.append(np.full(len(m.model), k))
        model.append(m.model)
        R.append(m.R)
        t.append(m.t)
    R_all = np.concatenate(R) if R else np.zeros((0, 3, 3))
    q = np.full((len(R_all), 4), np.nan)
    ok = np.all(np.isfinite(R_all), axis=(1, 2))
    if ok.any():
        q[ok] = quat.from_matrix(R_all[ok])
    n_in = np.add.reduceat(inlier, corr.ptr[:-1]) if p else np.zeros(0, np.int64)
    ratio = n_in / np.maximum(np.diff(corr.ptr), 1)
    w = np.where(np.isfinite(rms), pair_weight(ratio, n_in, np.nan_to_num(rms), sigma0_px), 0.0)
    cat = (lambda xs, shape: np.concatenate(xs) if xs else np.zeros(shape))
    return PairEstimates(inlier, n_in.astype(np.int32), ratio, rms, w,
                         cat(pair, 0).astype(np.int64), cat(model, 0).astype(np.int8), q,
                         cat(t, (0, 3)))
