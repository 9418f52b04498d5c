"""COLMAP models in and out of the dataset format, so that COLMAP users can bring their data.

Import: a COLMAP sparse model (``cameras``/``images`` files, binary or text, whatever
``pycolmap.Reconstruction`` reads) and its image folder become a dataset folder (images/,
poses.csv, camera.yaml). COLMAP's world frame has no "up": the floor plane is the plane normal to
an up direction chosen with ``up`` (the cameras' mean up vector, a plane fitted through the camera
centres, or a given axis such as ``+z``); positions and headings are the camera centres and viewing
directions projected onto it. Images whose centres lie within ``merge_radius`` of each other
(complete linkage) are one pose, and the poses are snapped to a grid of ``spacing``.

Export: a dataset's results become a COLMAP database and a sparse model. The database is the poses
stage's per-component ``colmap/databases/<component>.db`` merged into one (our keypoints, the class
matches of every candidate pair and COLMAP's verified two-view geometries; see
:mod:`landmarkdb.poses.colmap`) with our SIFT
descriptors added; the model holds one method's poses from ``poses.parquet`` (``ours`` by default)
with the database's camera, image ids and keypoints, and the 3-D points that COLMAP's point
triangulator finds from the database's verified matches with those poses held fixed.

Pixel convention: COLMAP puts the centre of the top-left pixel at (0.5, 0.5), we at (0, 0).

CLI::

    python -m landmarkdb.colmap_io import MODEL_DIR IMAGES_DIR DATASET_DIR [--spacing S] ...
    python -m landmarkdb.colmap_io export DATASET_DIR OUT_DIR [--method ours] [--text]
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path, PurePosixPath

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pycolmap
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from .artifacts import read_parquet, record_digest, umask_mode, write_text
from .camera import Camera
from .colmap_files import check_model_files
from .dataset import (POSES_CSV_SCHEMA, camera_to_yaml, check_images, check_pose_graph,
                      poses_to_csv, read_camera, read_poses)
from .errors import InputError, shown
from .features import descriptors
from .pose_graph import PositionGraph, snap_to_grid
from .poses.tables import CENTRE, QUAT_CFW

_PIXEL_SHIFT = 0.5
# Models that are a pinhole when their distortion parameters are zero (fisheye models are not).
_PINHOLE_LIKE = ("SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV", "FULL_OPENCV")
_AXES = {f"{s}{a}": (1.0 if s == "+" else -1.0) * np.eye(3)[k]
         for k, a in enumerate("xyz") for s in "+-"}
UP_CHOICES = ("cameras", "plane", *_AXES)


def pinhole_camera(cam: pycolmap.Camera, source: str | os.PathLike) -> Camera:
    """Our pinhole camera from a COLMAP camera; radial models only with zero distortion."""
    model = cam.model.name
    if model not in _PINHOLE_LIKE:
        raise InputError(source, f"camera {cam.camera_id}: model {model} is not a pinhole camera; "
                                 "undistort the images first (COLMAP image_undistorter)")
    extra = np.asarray(cam.params)[list(cam.extra_params_idxs())]
    if np.any(extra != 0):
        raise InputError(source, f"camera {cam.camera_id}: model {model} has distortion "
                                 f"{cam.params_info} = {list(np.asarray(cam.params))}; only PINHOLE "
                                 "(or zero distortion) is supported: undistort the images first "
                                 "(COLMAP image_undistorter)")
    f = (float(cam.focal_length_x), float(cam.focal_length_y))
    if not (np.all(np.isfinite(f)) and min(f) > 0 and cam.width > 0 and cam.height > 0):
        raise InputError(source, f"camera {cam.camera_id}: focal length {f[0]:g}, {f[1]:g} px and size "
                                 f"{cam.width}x{cam.height} must be positive (a cut or damaged "
                                 "cameras file?)")
    return Camera(int(cam.width), int(cam.height), float(cam.focal_length_x),
                  float(cam.focal_length_y), float(cam.principal_point_x) - _PIXEL_SHIFT,
                  float(cam.principal_point_y) - _PIXEL_SHIFT)


def floor_basis(centres: np.ndarray, camera_up: np.ndarray, up: str, source: str) -> np.ndarray:
    """Rows e1, e2, n: an orthonormal right-handed frame whose n is "up" and e1, e2 span the floor.

    ``camera_up`` (n, 3) is each camera's up vector (-y of the camera) in the model frame.
    ``up``: "cameras" (their mean), "plane" (normal of the least-squares plane through the
    centres, oriented like the cameras' up) or an axis "+x" ... "-z". e1 is the model axis most
    orthogonal to n, projected onto the floor.
    """
    mean_up = camera_up.mean(axis=0)
    if up == "cameras":
        n = mean_up
    elif up == "plane":
        if len(centres) < 3:
            raise InputError(source, f"up=plane needs >= 3 camera centres, the model has {len(centres)}")
        _, s, vt = np.linalg.svd(centres - centres.mean(axis=0))
        if s[1] <= 1e-9 * s[0]:
            raise InputError(source, "the camera centres are collinear: no floor plane through them; "
                                     "use up=cameras or an axis")
        n = vt[2] if vt[2] @ mean_up >= 0 else -vt[2]
    elif up in _AXES:
        n = _AXES[up]
    else:
        raise ValueError(f"up must be one of {UP_CHOICES}, got {up!r}")
    norm = np.linalg.norm(n)
    if not norm > 1e-9:
        raise InputError(source, "the cameras' up vectors cancel out: choose up=plane or an axis")
    n = n / norm
    axis = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = axis - (axis @ n) * n
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(n, e1), n])


def floor_poses(centres: np.ndarray, viewing: np.ndarray, basis: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Floor positions (n, 2) and headings (deg in [0, 360), counter-clockwise from e1)."""
    xy = centres @ basis[:2].T
    d = viewing @ basis[:2].T
    return xy, np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 360.0


def group_poses(xy: np.ndarray, radius: float) -> np.ndarray:
    """Label (n,) per image: images whose positions are all within ``radius`` form one pose
    (complete linkage), so two images farther apart than ``radius`` never share a pose."""
    if len(xy) < 2:
        return np.zeros(len(xy), dtype=np.int64)
    return fcluster(linkage(xy, method="complete"), t=radius, criterion="distance").astype(np.int64) - 1


def grid_angle(xy: np.ndarray) -> float:
    """Orientation (deg, in [-45, 45)) of a square grid through the points: the 4-fold circular
    mean of the directions from each point to its nearest neighbour (0 for fewer than 2 points)."""
    if len(xy) < 2:
        return 0.0
    _, nearest = cKDTree(xy).query(xy, k=2)
    d = xy[nearest[:, 1]] - xy
    z = np.exp(4j * np.arctan2(d[:, 1], d[:, 0])).sum()
    return float(np.degrees(np.angle(z) / 4)) if abs(z) > 1e-9 else 0.0


def poses_from_model(names: list[str], xy: np.ndarray, yaw_deg: np.ndarray, spacing: float | None,
                     merge_radius: float, source: str, align: bool = True) -> pa.Table:
    """A poses table (dataset format, grid indices snapped) from per-image floor poses.

    A pose's position is the mean of its images'. With ``align`` the floor frame is first turned
    about its origin so that the poses' grid runs along x and y (:func:`grid_angle`); a model's
    axes are arbitrary, and snapping needs the grid axis-aligned. Pose ids run over grid_j then
    grid_i, rows over pose then image name. Two poses in one grid cell are an InputError.
    """
    label = group_poses(xy, merge_radius)
    n_poses = int(label.max()) + 1 if len(label) else 0
    pos = np.stack([np.bincount(label, weights=xy[:, k], minlength=n_poses) for k in range(2)], axis=1)
    pos /= np.bincount(label, minlength=n_poses)[:, None]
    if spacing is None:
        return _gridless_poses(names, label, pos, yaw_deg)
    if align:
        turn = -grid_angle(pos)
        pos = pos @ Rotation.from_euler("z", turn, degrees=True).as_matrix()[:2, :2].T
        yaw_deg = (yaw_deg + turn) % 360.0
    cells = snap_to_grid(pos, spacing)
    order = np.lexsort((cells[:, 0], cells[:, 1]))
    for a, b in zip(order[:-1], order[1:]):
        if np.array_equal(cells[a], cells[b]):
            first = [names[i] for i in np.flatnonzero(label == a)]
            second = [names[i] for i in np.flatnonzero(label == b)]
            raise InputError(source, f"the poses of images {first} at ({pos[a, 0]:.3f}, "
                                     f"{pos[a, 1]:.3f}) and {second} at ({pos[b, 0]:.3f}, "
                                     f"{pos[b, 1]:.3f}) snap to one grid cell "
                                     f"{tuple(cells[a].tolist())} at spacing {spacing:g}: use a "
                                     "smaller spacing or a larger merge radius")
    pose_id = np.empty(n_poses, dtype=np.int64)
    pose_id[order] = np.arange(n_poses)
    rows = sorted(range(len(names)), key=lambda i: (pose_id[label[i]], names[i]))
    p = label[rows]
    return pa.table({
        "image": [names[i] for i in rows], "pose": pose_id[p],
        "grid_i": cells[p, 0], "grid_j": cells[p, 1], "x": pos[p, 0], "y": pos[p, 1],
        "yaw_deg": yaw_deg[rows],
    }, schema=POSES_CSV_SCHEMA)


def _gridless_poses(names: list[str], label: np.ndarray, pos: np.ndarray, yaw_deg: np.ndarray
                    ) -> pa.Table:
    """A poses table without grid indices (the pipeline joins the poses by position): pose ids in
    order of their first image name, rows over pose then image name."""
    order = sorted(range(len(names)), key=lambda i: names[i])
    first = {}
    for i in order:
        first.setdefault(int(label[i]), len(first))
    pose_id = np.array([first[int(lab)] for lab in label])
    rows = sorted(range(len(names)), key=lambda i: (pose_id[i], names[i]))
    return pa.table({
        "image": [names[i] for i in rows], "pose": pose_id[rows], "grid_i": [None] * len(rows),
        "grid_j": [None] * len(rows), "x": pos[label[rows], 0], "y": pos[label[rows], 1],
        "yaw_deg": yaw_deg[rows],
    }, schema=POSES_CSV_SCHEMA)


def default_merge_radius(xy: np.ndarray, spacing: float | None) -> float:
    """Images closer than this are one pose: half the grid spacing, or without a grid 1 % of the
    extent of the floor positions (a robot turning on the spot gives images at ~one centre)."""
    if spacing is not None:
        return spacing / 2
    extent = float(np.ptp(xy, axis=0).max()) if len(xy) else 0.0
    return max(0.01 * extent, 1e-9)


def validate_import(dataset_dir: Path, spacing: float | None) -> None:
    """The imported dataset passes the pipeline's own checks of poses.csv, camera.yaml, the pose
    graph (default config: the 4-connected grid of the snapped indices, or the position graph) and
    the images/ listing; the image files are the model's own and are not decoded here."""
    poses = read_poses(dataset_dir / "poses.csv")
    read_camera(dataset_dir / "camera.yaml")
    check_pose_graph(poses, 4, dataset_dir / "poses.csv", None if spacing is not None else PositionGraph())
    check_images(poses, dataset_dir / "images", dataset_dir / "poses.csv")


def _read_model(model_dir: str | os.PathLike) -> pycolmap.Reconstruction:
    path = Path(model_dir)
    if not path.is_dir():
        raise InputError(path, "COLMAP model folder not found")
    check_model_files(path)  # pycolmap trusts record counts: a cut file crashes or hangs it
    try:
        return pycolmap.Reconstruction(path)
    except (RuntimeError, ValueError, IndexError, KeyError) as exc:
        raise InputError(path, f"not a readable COLMAP model (cameras, images, points3D as .bin or "
                               f".txt): {exc}") from None


def image_source(images_dir: str | os.PathLike, name: str, source: str) -> Path:
    """The file of a model's image name: a relative path inside ``images_dir`` (no absolute
    path, no ``..``, no link that leads out of it), else an InputError naming the value."""
    rel = PurePosixPath(name)
    if not name or rel.is_absolute() or ".." in rel.parts or "\\" in name:
        raise InputError(source, f"image name {shown(name, 300)} must be a relative path inside the image "
                                 "folder (no absolute path, no '..')")
    folder = Path(images_dir).resolve()
    path = Path(images_dir) / rel
    if not path.is_file():
        raise InputError(path, "image of the model not found")
    if folder not in path.resolve().parents:
        raise InputError(path, f"image {shown(name)} is a link that leads out of {images_dir} (to "
                               f"{shown(str(path.resolve()), 200)})")
    return path


def import_model(model_dir: str | os.PathLike, images_dir: str | os.PathLike,
                 dataset_dir: str | os.PathLike, *, spacing: float | None = None,
                 merge_radius: float | None = None,
                 up: str = "cameras", align: bool = True, scale: float = 1.0,
                 symlink: bool = False) -> pa.Table:
    """Write dataset_dir/{images/, poses.csv, camera.yaml} from a COLMAP model; returns the poses.

    Only registered images are taken. ``scale`` converts model units to metres; ``spacing`` and
    ``merge_radius`` (:func:`default_merge_radius`) are in metres; without ``spacing`` no grid
    indices are written (the pipeline joins the poses by position); ``align``: see
    :func:`poses_from_model`. The written dataset must pass :func:`validate_import`, else it is
    removed again.
    Image names with folders ("cam0/1.png") become flat names ("cam0_1.png").
    """
    if (spacing is not None and not spacing > 0) or not scale > 0:
        raise ValueError("spacing and scale must be positive")
    src = str(model_dir)
    rec = _read_model(model_dir)
    images = sorted((im for im in rec.images.values() if im.has_pose), key=lambda im: im.name)
    if not images:
        raise InputError(src, "the model has no registered image")
    cams = {im.camera_id for im in images}
    camera = pinhole_camera(rec.cameras[min(cams)], src)
    for cid in sorted(cams):
        if pinhole_camera(rec.cameras[cid], src) != camera:
            raise InputError(src, f"cameras {min(cams)} and {cid} differ: a dataset has one camera")
    names = [im.name.replace("/", "_") for im in images]
    if len(set(names)) < len(names):
        raise InputError(src, "image names collide once their folders are flattened")
    sources = [image_source(images_dir, im.name, src) for im in images]
    centres = np.array([im.projection_center() for im in images]) * scale
    viewing = np.array([im.viewing_direction() for im in images])
    camera_up = np.array([-im.cam_from_world().rotation.matrix()[1] for im in images])
    basis = floor_basis(centres, camera_up, up, src)
    xy, yaw = floor_poses(centres, viewing, basis)
    radius = default_merge_radius(xy, spacing) if merge_radius is None else merge_radius
    poses = poses_from_model(names, xy, yaw, spacing, radius, src, align)
    out = Path(dataset_dir)
    if any((out / f).exists() or (out / f).is_symlink() for f in ("images", "poses.csv", "camera.yaml")):
        raise InputError(out, "already holds a dataset (images/, poses.csv or camera.yaml); choose a "
                              "new folder")
    created = not out.exists()
    try:  # built in a hidden folder inside it and moved into place: a failure leaves nothing
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=f".{out.name}.", dir=out) as tmp:
            (Path(tmp) / "images").mkdir()
            for s, name in zip(sources, names):
                dest = Path(tmp) / "images" / name
                if symlink:
                    dest.symlink_to(s.resolve())
                else:
                    shutil.copy2(s, dest)
            os.chmod(Path(tmp) / "images", umask_mode(0o777))
            write_text(Path(tmp) / "camera.yaml", camera_to_yaml(camera))
            write_text(Path(tmp) / "poses.csv", poses_to_csv(poses))
            for f in ("images", "camera.yaml", "poses.csv"):
                os.replace(Path(tmp) / f, out / f)
    except OSError as exc:
        if created:
            shutil.rmtree(out, ignore_errors=True)
        raise InputError(exc.filename or out, f"cannot be written: {exc.strerror or exc}") from None
    try:
        validate_import(out, spacing)
    except InputError:  # a dataset the pipeline would refuse is not left behind
        shutil.rmtree(out / "images")
        for name in ("camera.yaml", "poses.csv"):
            (out / name).unlink()
        if created:
            shutil.rmtree(out, ignore_errors=True)
        raise
    return poses


def _image_descriptors(features: pa.Table, name: str, n_keypoints: int, source: str) -> np.ndarray:
    """(n_keypoints, 128) uint8 descriptors of one image in keypoint order."""
    rows = features.filter(pc.equal(features.column("image"), name))
    kp = np.asarray(rows.column("keypoint"), dtype=np.int64)
    if len(kp) != n_keypoints or not np.array_equal(np.sort(kp), np.arange(n_keypoints)):
        raise InputError(source, f"image {name!r}: {len(kp)} keypoints but {n_keypoints} in the COLMAP "
                                 "database (rerun the poses stage)")
    out = np.empty((n_keypoints, descriptors(rows).shape[1]), dtype=np.uint8)
    out[kp] = descriptors(rows)
    return out


def _merge_databases(sources: list[Path], merged: Path) -> None:
    """One database of the poses stage's per-component ones (COLMAP's database merger: images
    renumbered, one camera per component); InputError naming an unreadable one. Only copies are
    opened (opening a database may rewrite it), so the poses stage's databases stay as written."""
    copies = [merged.with_name(f".source_{k}.db") for k in range(len(sources))]
    for source, copy in zip(sources, copies):
        shutil.copyfile(source, copy)
        try:
            pycolmap.Database.open(copy).close()
        except (RuntimeError, ValueError) as exc:
            raise InputError(source, f"not a readable COLMAP database ({shown(str(exc), 200)}); make "
                                     f"it again with: snakemake --cores 2 --forcerun {source}") from None
    copies[0].replace(merged)
    for copy in copies[1:]:
        step = merged.with_name(merged.name + ".merging")
        first, second, both = (pycolmap.Database.open(f) for f in (merged, copy, step))
        try:
            pycolmap.Database.merge(first, second, both)
        finally:
            for db in (first, second, both):
                db.close()
        step.replace(merged)
        copy.unlink()


def export_model(dataset_dir: str | os.PathLike, out_dir: str | os.PathLike, *, method: str = "ours",
                 text: bool = False) -> pycolmap.Reconstruction:
    """Write out_dir/database.db and out_dir/sparse/0/ (a COLMAP model of ``method``'s poses).

    Needs the dataset's images/, features.parquet, poses.parquet and the poses stage's
    databases (colmap/databases/<component>.db, merged into one). Unregistered images are left
    out of the model; the database keeps every image of a component. Points are triangulated with
    the poses fixed (they stay exactly as fitted).

    ``out_dir`` must be new (or an empty folder). Everything is written into a hidden sibling
    folder that is renamed to ``out_dir`` at the end, so a failure leaves no partial export; the
    digest of the finished folder goes to its sidecar ``<out_dir>.provenance.json``.
    """
    root = Path(dataset_dir)
    sources = sorted((root / "colmap" / "databases").glob("*.db"), key=lambda f: int(f.stem))
    if not sources:
        raise InputError(root / "colmap" / "databases",
                         "no database: run the poses stage first (it writes them)")
    read_camera(root / "camera.yaml")  # the dataset must still be valid
    fitted = read_parquet(root / "poses.parquet", ["image", "method", *QUAT_CFW, *CENTRE, "registered"])
    methods = sorted(set(fitted.column("method").to_pylist()))
    if method not in methods:
        raise InputError(root / "poses.parquet", f"no method {method!r} (has {', '.join(methods)})")
    fitted = fitted.filter(pc.equal(fitted.column("method"), method))
    features = read_parquet(root / "features.parquet", ["image", "keypoint", "descriptor"])
    out = Path(out_dir)
    if out.is_symlink() or (out.exists() and (not out.is_dir() or any(out.iterdir()))):
        raise InputError(out, "already exists; choose a new folder for the export")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    except OSError as exc:
        raise InputError(out, f"cannot be written: {exc.strerror or exc}") from None
    try:
        rec = _write_export(root, sources, fitted, features, tmp, text)
        os.chmod(tmp, umask_mode(0o777))  # mkdtemp made it 0700
        os.replace(tmp, out)
        again = f"python -m landmarkdb.colmap_io export {root} {out} --method {method}"
        record_digest(out, "colmap_io export", remake=again + (" --text" if text else ""))
    except BaseException as exc:
        if not tmp.exists():  # renamed already: writing the sidecar failed
            shutil.rmtree(out, ignore_errors=True)
        if isinstance(exc, OSError):
            raise InputError(exc.filename or out, f"cannot be written: {exc.strerror or exc}") from None
        raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return rec


def _write_export(root: Path, sources: list[Path], fitted: pa.Table, features: pa.Table, out: Path,
                  text: bool) -> pycolmap.Reconstruction:
    """Write database.db and sparse/0/ of :func:`export_model` into the (new, empty) folder ``out``."""
    database = out / "database.db"
    _merge_databases(sources, database)
    db = pycolmap.Database.open(database)
    try:
        cameras = db.read_all_cameras()
        images = {im.name: im for im in db.read_all_images()}
        with pycolmap.DatabaseTransaction(db):
            db.clear_descriptors()
            for name, im in images.items():
                desc = _image_descriptors(features, name, db.num_keypoints_for_image(im.image_id),
                                          str(root / "features.parquet"))
                db.write_descriptors(im.image_id, pycolmap.FeatureDescriptors(
                    pycolmap.FeatureExtractorType.SIFT, desc))
        keypoints = {name: db.read_keypoints(im.image_id)[:, :2] for name, im in images.items()}
    finally:
        db.close()
    rec = pycolmap.Reconstruction()
    for cam in cameras:
        rec.add_camera_with_trivial_rig(cam)
    q = np.c_[tuple(np.asarray(fitted.column(c)) for c in QUAT_CFW)]
    c = np.c_[tuple(np.asarray(fitted.column(k)) for k in CENTRE)]
    for name, qi, ci, reg in zip(fitted.column("image").to_pylist(), q, c,
                                 fitted.column("registered").to_pylist()):
        if not reg:
            continue
        if name not in images:
            raise InputError(root / "poses.parquet", f"image {name!r} is in no database of {root}/colmap/databases")
        im = images[name]
        rot = pycolmap.Rotation3d(np.r_[qi[1:], qi[0]] / np.linalg.norm(qi))  # x, y, z, w
        pose = pycolmap.Rigid3d(rot, -rot.matrix() @ ci)
        rec.add_image_with_trivial_frame(
            pycolmap.Image(name=name, keypoints=keypoints[name].astype(np.float64),
                           camera_id=im.camera_id, image_id=im.image_id), pose)
    if rec.num_reg_images() >= 2:  # COLMAP's point_triangulator: the poses stay fixed
        with tempfile.TemporaryDirectory() as tmp:
            rec = pycolmap.triangulate_points(rec, database, root / "images", tmp)
    model = out / "sparse" / "0"
    model.mkdir(parents=True, exist_ok=True)
    (rec.write_text if text else rec.write)(model)
    return rec


def _positive(text: str) -> float:
    """argparse type: a positive number."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def main(argv: list[str] | None = None) -> int:
    """The command line; an InputError becomes one message on stderr and exit status 1."""
    ap = argparse.ArgumentParser(prog="python -m landmarkdb.colmap_io",
                                 description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    imp = sub.add_parser("import", help="a COLMAP model -> a dataset folder (images/, poses.csv, "
                                        "camera.yaml)")
    imp.add_argument("model_dir", help="COLMAP sparse model folder (e.g. sparse/0), binary or text")
    imp.add_argument("images_dir", help="the folder the model's image names are relative to")
    imp.add_argument("dataset_dir", help="new dataset folder, e.g. data/mylab")
    imp.add_argument("--spacing", type=_positive, default=None,
                     help="snap the poses to a grid of this spacing (m); default: no grid indices, "
                          "the pipeline joins the poses by position")
    imp.add_argument("--merge-radius", type=_positive, default=None,
                     help="images within this distance of each other are one pose (m; default "
                          "spacing/2, or without a grid 1%% of the extent of the positions)")
    imp.add_argument("--up", choices=UP_CHOICES, default="cameras",
                     help="up direction: the cameras' mean up vector (default), the plane through the "
                          "camera centres, or a model axis")
    imp.add_argument("--no-align", dest="align", action="store_false",
                     help="keep the model's axes in the floor plane (default: turn the frame so that "
                          "the poses' grid runs along x and y)")
    imp.add_argument("--scale", type=_positive, default=1.0, help="metres per model unit (default 1)")
    imp.add_argument("--symlink", action="store_true", help="link the images instead of copying them")
    exp = sub.add_parser("export", help="a dataset's results -> COLMAP database.db and sparse/0/")
    exp.add_argument("dataset_dir", help="a processed dataset folder, e.g. data/room")
    exp.add_argument("out_dir", help="output folder (database.db, sparse/0/)")
    exp.add_argument("--method", default="ours",
                     help="which poses of poses.parquet: ours (default), colmap_incremental, "
                          "colmap_global, truth (presets)")
    exp.add_argument("--text", action="store_true", help="write the model as text instead of binary")
    args = ap.parse_args(argv)
    try:
        if args.command == "import":
            poses = import_model(args.model_dir, args.images_dir, args.dataset_dir, spacing=args.spacing,
                                 merge_radius=args.merge_radius, up=args.up, align=args.align,
                                 scale=args.scale, symlink=args.symlink)
            n_poses = len(np.unique(np.asarray(poses.column("pose"))))
            print(f"{args.dataset_dir}: {poses.num_rows} images at {n_poses} poses")
        else:
            rec = export_model(args.dataset_dir, args.out_dir, method=args.method, text=args.text)
            print(f"{args.out_dir}: database.db and sparse/0 with {rec.num_reg_images()} posed images")
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a file system error: folder without permission, full disk
        print(f"error: {exc.filename or args.command}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
