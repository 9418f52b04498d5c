"""Errors of estimated camera poses against a reference (ground truth or another method).

The estimate is first brought into the reference's frame by the similarity that best maps its
centres onto the reference centres (over images registered by both), the usual way to compare
reconstructions whose gauge is arbitrary; for centres on a line (a straight drive), which leave
the rotation about the line free, the rotation is the mean camera rotation between the frames
instead. Rotation error: angle of R_est R_refᵀ of the cam_from_world rotations; position error:
distance between camera centres; tilt error: angle between the two world up (+z) directions seen
from each camera, without any alignment (a method leaning by a constant rotation, which the
alignment would hide).
"""

from __future__ import annotations

import numpy as np

from .. import quaternion as quat
from ..alignment import align_by_rotations, align_poses


def compare(q_est: np.ndarray, c_est: np.ndarray, reg_est: np.ndarray, q_ref: np.ndarray,
            c_ref: np.ndarray, reg_ref: np.ndarray, model: np.ndarray | None = None
            ) -> dict:
    """registered (count), rot_err_deg_median/max and pos_err_m_median over common images.

    ``model`` (n,) numbers the estimate's separate models (each in its own gauge, as COLMAP's
    per component; −1 = in none): each model is then aligned on its own, its errors go into
    ``models`` (one entry per model, in model order) and the top-level errors pool the images
    of every model of at least 3 compared images.
    """
    single = model is None
    model = np.where(reg_est, 0, -1) if single else np.asarray(model)
    common = reg_est & reg_ref
    out: dict = {"registered": int(reg_est.sum())}
    rot, pos, tilt, per_model, compared = [], [], [], [], 0
    for k in np.unique(model[model >= 0]).tolist():
        sel = common & (model == k)
        errors = _errors(q_est, c_est, q_ref, c_ref, sel) if sel.sum() >= 3 else None
        if errors is not None:
            rot.append(errors[0])
            pos.append(errors[1])
            tilt.append(errors[2])
            compared += int(sel.sum())
        per_model.append({"model": k, "registered": int((reg_est & (model == k)).sum()),
                          "compared": int(sel.sum()) if errors is not None else 0}
                         | _summary(errors))
    out["compared"] = compared
    pooled = None if not rot else tuple(np.concatenate(e) for e in (rot, pos, tilt))
    out |= _summary(pooled)
    if not single:
        out["models"] = per_model
    return out


def _errors(q_est: np.ndarray, c_est: np.ndarray, q_ref: np.ndarray, c_ref: np.ndarray,
            sel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation, position and tilt errors of the selected images after their own alignment."""
    # up error in the method's own frame (ours and COLMAP's are put into the nominal, z-up one)
    tilt = np.degrees(np.arccos(np.clip(np.sum(
        quat.to_matrix(q_est[sel])[:, :, 2] * quat.to_matrix(q_ref[sel])[:, :, 2],
        axis=1), -1.0, 1.0)))
    if _collinear(c_ref[sel]):
        q, c = align_by_rotations(q_est, c_est, sel, q_ref, c_ref)
    else:
        q, c = align_poses(q_est, c_est, sel, c_ref)
    return (quat.angle_deg(q[sel], q_ref[sel]), np.linalg.norm(c[sel] - c_ref[sel], axis=1), tilt)


def _summary(errors: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> dict:
    """Median and max rotation error, median position and tilt error (None without errors)."""
    if errors is None:
        return {"rot_err_deg_median": None, "rot_err_deg_max": None, "pos_err_m_median": None,
                "tilt_err_deg_median": None}
    rot, pos, tilt = errors
    return {"rot_err_deg_median": float(np.median(rot)), "rot_err_deg_max": float(rot.max()),
            "pos_err_m_median": float(np.median(pos)), "tilt_err_deg_median": float(np.median(tilt))}


def _collinear(points: np.ndarray) -> bool:
    """Centres whose spread across is under a tenth of their length (a straight drive)."""
    sv = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return bool(sv[1] < 0.1 * sv[0])


COLMAP_METHODS = ("colmap_incremental", "colmap_global")  # those of config poses.colmap.mappers run
OPTIONAL = ("ours_refined",)  # present when its rule ran (poses.refine.enabled)


def poses_metrics(methods: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
                  timings: dict[str, dict], models: dict[str, np.ndarray] | None = None) -> dict:
    """The ``poses`` metrics section: per method its errors, registered count and seconds.

    ``methods`` holds "ours", the COLMAP methods that ran (any of COLMAP_METHODS) and the
    OPTIONAL ones that ran. Errors are against "truth" when it is among ``methods``; otherwise
    ours and the other COLMAP models are compared with the first COLMAP model (incremental when
    it ran), and that one with ours. ``seconds`` is the time from the same matches to poses:
    ours = pair estimation + fit, ours_refined = that plus the bundle adjustment, COLMAP = its
    two-view verification + mapping (the parts are reported too). ``models`` gives per COLMAP
    method the model of every image (see :func:`compare`); its ``models`` list then holds every
    model built (``timings[m]["models"]``, one registering fewer than 3 images unscored) with its
    component and COLMAP index.
    """
    models = models or {}
    colmap = [m for m in COLMAP_METHODS if m in methods]
    out: dict = {"images": int(len(next(iter(methods.values()))[2]))}
    for m in ("ours", *colmap, *(m for m in OPTIONAL if m in methods)):
        if "truth" in methods:
            ref = "truth"
        else:
            ref = "ours" if m == colmap[0] else colmap[0]
        out[m] = compare(*methods[m], *methods[ref], model=models.get(m)) | {"reference": ref}
    pairs, database = timings["pairs"], timings["colmap_database"]
    ours = timings["ours"]
    out["ours"] |= {"seconds": pairs["seconds"] + ours["fit_seconds"],
                    "pair_seconds": pairs["seconds"]} | ours
    if "ours_refined" in out:
        refined = timings["ours_refined"]
        out["ours_refined"] |= {"seconds": out["ours"]["seconds"] + refined["refine_seconds"]
                                } | refined
    for m in colmap:
        t = timings[m]
        out[m] |= {"seconds": database["verify_seconds"] + t["map_seconds"],
                   "verify_seconds": database["verify_seconds"], "map_seconds": t["map_seconds"],
                   "points3D": t["points3D"]}
        if m in models and "models" in t:  # every model built, scored or not (< 3 images)
            scored = {e["model"]: e for e in out[m]["models"]}
            out[m]["models"] = [
                scored.get(k, {"model": k, "registered": 0, "compared": 0} | _summary(None))
                | {"component": b["component"], "sparse": b["sparse"], "points3D": b["points3D"]}
                for k, b in enumerate(t["models"])]
    out["pairs"] = {"candidates": pairs["candidates"], "estimated": pairs["estimated"],
                    "inliers_median": pairs["inliers_median"],
                    "colmap_verified": database["verified_pairs"]}
    for m in colmap:  # speedup_vs_colmap_incremental, speedup_vs_colmap_global
        out[f"speedup_vs_{m}"] = out[m]["seconds"] / out["ours"]["seconds"]
    return out
