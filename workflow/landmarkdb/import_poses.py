"""Captures with known camera poses in common formats -> the dataset format, with their truth.

Two formats are read: Strecha's multi-view benchmark (``gt_cameras/<image>.camera``: K, distortion,
R camera-to-world, camera centre C, image size; images in ``images/``) and KITTI odometry
(``poses.txt``: per frame the 3 x 4 camera-to-world [R | t] row-major; ``calib.txt``: P0, the
line 'P0: ...' or the first line, whose first 3 x 3 block is K; images in ``images/``). Both
become a dataset folder (images/, poses.csv without grid indices, so the pose graph is built
from the positions, camera.yaml) plus
``gt/cameras.parquet`` with the true poses in the schema of the rendered presets, which the poses
stage then scores against.

World frame of the dataset: z is the cameras' own up direction (Strecha: minus the mean image-down
axis; KITTI: -y of camera 0, whose x-z plane is the ground), x is the first camera's viewing
direction on the floor, the origin is the mean camera centre. Every image is its own pose; its
nominal position and heading in poses.csv are the true ones projected onto the floor, or with
``noise`` seeded Gaussian errors of ``noise_m`` per axis and ``noise_deg`` in heading, as a
robot's odometry would give them.

Held-out queries (``queries="every:N"``): every N-th image, starting at image N // 2 so that each
lies between database images, leaves the database and becomes ``queries/`` in the dataset format
(images/, camera.yaml, poses.csv with the *true* floor pose as the truth, gt/cameras.parquet), a
single-image query each: no query is a database image. A sequence (KITTI) may also become a
trajectory (``trajectory=NAME``): the held-out frames in order, as
``trajectories/NAME/`` (one camera at heading offset 0; frames.csv with the true poses and, as
odometry, the true increments between consecutive held-out frames plus errors drawn from the
tracking stage's odometry noise model of the project's config.yaml, seeded), so the trackers run
on real images that never entered the database.

CLI::

    python -m landmarkdb.import_poses strecha SRC DATASET_DIR [--noise] [--every N] [--symlink]
                                      [--queries every:N]
    python -m landmarkdb.import_poses kitti SRC DATASET_DIR [--noise] [--every N] [--symlink]
                                      [--queries every:N [--trajectory NAME]]
"""

from __future__ import annotations

import argparse
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
from scipy.spatial.transform import Rotation

from .artifacts import write_parquet, write_text
from .camera import Camera, world_from_cam
from .config import ConfigError, validate_config
from .dataset import MAX_IMAGE_SIDE, POSES_CSV_SCHEMA, camera_to_yaml, poses_to_csv, read_dataset
from .errors import InputError
from .localize.queries import read_queries
from .pose_graph import PositionGraph
from .reader import Column, member, read_text, value
from .tracking.motion import OdometryNoise
from .tracking.recording import frames_csv, images_csv, read_recording, rig_yaml
from .tracking.trajectory import noisy_odometry

FORMATS = ("strecha", "kitti")
TRUTH_COLUMNS = ("image", "pose", "qw", "qx", "qy", "qz", "tx", "ty", "tz", "center_x", "center_y",
                 "center_z", "yaw_deg", "pitch_deg", "roll_deg", "gain")
TRUTH_SCHEMA = pa.schema([("image", pa.string()), ("pose", pa.int32())]
                         + [(c, pa.float64()) for c in TRUTH_COLUMNS[2:]])


@dataclass(frozen=True)
class Capture:
    """Images with their true cameras in the capture's own world frame."""

    names: list[str]
    world_from_cam: np.ndarray  # (n, 3, 3) rotations camera -> world
    centres: np.ndarray         # (n, 3) camera centres (m)
    up: np.ndarray              # (3,) the capture's up direction in its world frame
    camera: Camera
    images: Path


KITTI_CAMERA_HEIGHT_M = 1.65  # KITTI's cameras above the road (Geiger et al., IJRR 2013): a trajectory's rig.yaml
ROTATION_TOL = 1e-4  # largest |R^T R - I| of a rotation read from a capture's pose file
_STRECHA_LINES = (("K", 3), ("K", 3), ("K", 3), ("distortion", 3), ("R", 3), ("R", 3), ("R", 3),
                  ("C", 3), ("size", 2))  # non-blank lines of a .camera file: field, count of numbers


def _text_numbers(path: Path, layout=None, every: tuple[str, int] = ("numbers", 0)) -> list[tuple[int, list[float]]]:
    """(line, numbers) of each non-blank line of a whitespace-separated text file, read by
    :mod:`landmarkdb.reader` (UTF-8, bounded numbers); ``layout``: the (field, count) of every
    line, in order, else ``every``: the (field, count) of each line. Messages name line and field."""
    rows = [(n, line.split()) for n, line in enumerate(read_text(path).splitlines(), start=1) if line.strip()]
    if layout is not None and len(rows) != len(layout):
        raise InputError(path, f"has {len(rows)} lines of numbers, a file of its kind {len(layout)} "
                               f"({', '.join(dict.fromkeys(f for f, _ in layout))})")
    out = []
    for k, (n, tokens) in enumerate(rows):
        field, want = layout[k] if layout is not None else every
        if len(tokens) != want:
            raise InputError(path, f"line {n}: {field} needs {want} numbers, has {len(tokens)}")
        out.append((n, [value(path, f"line {n}: {field} number {i + 1}", _NUMBER, t)
                        for i, t in enumerate(tokens)]))
    return out


_NUMBER = Column("number", float)


def check_rotation(R: np.ndarray, path: Path, where: str) -> np.ndarray:
    """``R`` if it is a rotation (orthonormal to ROTATION_TOL, determinant +1): a shear, a scale,
    a reflection or a zero matrix is refused, not projected onto the nearest rotation."""
    off = float(np.abs(R.T @ R - np.eye(3)).max())
    if off > ROTATION_TOL:
        raise InputError(path, f"{where}: not a rotation matrix (R^T R differs from the identity by "
                               f"{off:.3g}: a shear, a scale or zeros)")
    if np.linalg.det(R) < 0:
        raise InputError(path, f"{where}: a reflection (determinant -1), not a rotation matrix")
    return R


def _camera(K: np.ndarray, w: float, h: float, path: Path, where: str) -> Camera:
    """The pinhole camera of K and an image size, checked as camera.yaml is (positive focal
    lengths, integer size, principal point inside the image)."""
    if w != int(w) or h != int(h) or not (0 < w <= MAX_IMAGE_SIDE and 0 < h <= MAX_IMAGE_SIDE):
        raise InputError(path, f"{where}: image size {w:g} x {h:g} must be positive integers up to "
                               f"{MAX_IMAGE_SIDE}")
    fx, fy, cx, cy = (float(k) for k in (K[0, 0], K[1, 1], K[0, 2], K[1, 2]))
    if not (fx > 0 and fy > 0):
        raise InputError(path, f"{where}: focal lengths fx {fx:g}, fy {fy:g} must be positive")
    if not (-0.5 <= cx <= w - 0.5 and -0.5 <= cy <= h - 0.5):
        raise InputError(path, f"{where}: principal point ({cx:g}, {cy:g}) lies outside the {w:g} x {h:g} image")
    return Camera(int(w), int(h), fx, fy, cx, cy)


def image_size(path: Path) -> tuple[int, int]:
    """(width, height) from an image file's header; not a PNG or JPEG is an InputError naming it."""
    from PIL import Image  # local: only for the image size

    if not path.is_file():
        raise InputError(path, "image not found")
    limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # the header only: size checked below
    try:
        with Image.open(path, formats=("PNG", "JPEG")) as img:
            return img.size
    except (OSError, ValueError):
        raise InputError(path, "is not a PNG or JPEG image (unreadable header)") from None
    finally:
        Image.MAX_IMAGE_PIXELS = limit


def read_strecha(src: Path) -> Capture:
    """A Strecha-format capture: ``gt_cameras/<image>.camera`` per image of ``images/``."""
    if not (src / "images").is_dir():
        raise InputError(src / "images", "images folder not found")
    files = sorted((src / "gt_cameras").glob("*.camera"))
    if not files:
        raise InputError(src / "gt_cameras", "no .camera files")
    names, rots, centres, cams = [], [], [], {}
    for f in files:
        rows = _text_numbers(f, _STRECHA_LINES)
        v = np.array([x for _, r in rows for x in r])
        K, R, C, (w, h) = v[:9].reshape(3, 3), v[12:21].reshape(3, 3), v[21:24], v[24:26]
        if np.any(v[9:12] != 0):
            raise InputError(f, f"line {rows[3][0]}: radial distortion: only undistorted images are supported")
        check_rotation(R, f, f"lines {rows[4][0]}-{rows[6][0]} (R)")
        cam = _camera(K, w, h, f, f"lines {rows[0][0]}-{rows[2][0]} (K), line {rows[8][0]} (size)")
        names.append(f.name.removesuffix(".camera"))
        rots.append(R)
        centres.append(C)
        cams.setdefault(cam, f)
    if len(cams) > 1:
        a, b = list(cams.values())[:2]
        raise InputError(src / "gt_cameras", f"{len(cams)} different cameras ({a.name}, {b.name}, ...): "
                                             "a dataset has one")
    camera = next(iter(cams))
    for name, f in zip(names, files):
        size = image_size(member(src / "images", name, f, "its image"))
        if size != (camera.width, camera.height):
            raise InputError(src / "images" / name, f"is {size[0]}x{size[1]} px but {f} says "
                                                    f"{camera.width}x{camera.height}")
    rots = np.array(rots)
    return Capture(names, rots, np.array(centres), -rots[:, :, 1].mean(axis=0), camera, src / "images")


def read_kitti(src: Path) -> Capture:
    """A KITTI odometry sequence: ``poses.txt``, ``calib.txt`` (P0) and ``images/<frame>.*``."""
    poses_path, calib_path, images_dir = src / "poses.txt", src / "calib.txt", src / "images"
    rows = _text_numbers(poses_path, every=("[R | t]", 12))
    if not rows:
        raise InputError(poses_path, "no poses: every line holds the 12 numbers of a 3 x 4 matrix [R | t]")
    m = np.array([r for _, r in rows]).reshape(-1, 3, 4)
    for (n, _), pose in zip(rows, m):
        check_rotation(pose[:, :3], poses_path, f"line {n}: R (numbers 1-3, 5-7, 9-11)")
    lines = [(n, line.split()) for n, line in enumerate(read_text(calib_path).splitlines(), start=1)
             if line.strip()]
    n0, p0 = next(((n, v[1:]) for n, v in lines if v[0] == "P0:"), lines[0] if lines else (1, []))
    if len(p0) != 12:
        raise InputError(calib_path, f"line {n0}: P0 (the line 'P0: ...' or the first line) must hold the "
                                     f"12 numbers of a 3 x 4 projection matrix, has {len(p0)}")
    K = np.array([value(calib_path, f"line {n0}: P0 number {i + 1}", _NUMBER, t)
                  for i, t in enumerate(p0)]).reshape(3, 4)[:, :3]
    if not images_dir.is_dir():
        raise InputError(images_dir, "images folder not found")
    images = sorted(p for p in images_dir.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg"))
    if len(images) != len(m):
        raise InputError(images_dir, f"{len(images)} images but {len(m)} poses in {poses_path}")
    w, h = image_size(images[0])
    camera = _camera(K, w, h, calib_path, f"line {n0}: P0 with the size of {images[0].name}")
    for p in images[1:]:
        size = image_size(p)
        if size != (w, h):
            raise InputError(p, f"is {size[0]}x{size[1]} px but the first image {images[0].name} is {w}x{h}")
    return Capture([p.name for p in images], m[:, :, :3], m[:, :, 3], np.array([0.0, -1.0, 0.0]),
                   camera, images_dir)


def level_frame(capture: Capture) -> tuple[np.ndarray, np.ndarray]:
    """(rotation W from the capture's world to the dataset's, origin): z up, x along the first
    camera's viewing direction on the floor, origin at the mean camera centre."""
    z = capture.up / np.linalg.norm(capture.up)
    forward = capture.world_from_cam[0][:, 2]
    x = forward - (forward @ z) * z
    if np.linalg.norm(x) < 1e-6:
        raise InputError(capture.images, "the first camera looks straight up or down: no heading")
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z]), capture.centres.mean(axis=0)


def truth_table(capture: Capture, W: np.ndarray, origin: np.ndarray) -> pa.Table:
    """gt/cameras.parquet of the capture in the dataset frame (schema of the rendered presets)."""
    R_wc = np.einsum("ij,njk->nik", W, capture.world_from_cam)
    centre = (capture.centres - origin) @ W.T
    R_cw = R_wc.transpose(0, 2, 1)
    t = -np.einsum("nij,nj->ni", R_cw, centre)
    quat = Rotation.from_matrix(R_cw).as_quat(canonical=True)  # x, y, z, w
    yaw = np.degrees(np.arctan2(R_wc[:, 1, 2], R_wc[:, 0, 2]))
    tilt = np.array([world_from_cam(y).T @ r for y, r in zip(yaw, R_wc)])
    pitch, roll, _ = Rotation.from_matrix(tilt).as_euler("xzy", degrees=True).T
    n = len(capture.names)
    cols = [capture.names, np.arange(n), quat[:, 3], quat[:, 0], quat[:, 1], quat[:, 2], *t.T,
            *centre.T, yaw % 360.0, pitch, roll, np.ones(n)]
    return pa.table(dict(zip(TRUTH_COLUMNS, cols)), schema=TRUTH_SCHEMA)


def nominal_poses(truth: pa.Table, noise: bool, noise_m: float, noise_deg: float, seed: int) -> pa.Table:
    """poses.csv rows: one pose per image at its true floor position and heading, plus seeded
    Gaussian noise when ``noise``; no grid indices."""
    n = truth.num_rows
    x, y = np.asarray(truth.column("center_x")), np.asarray(truth.column("center_y"))
    yaw = np.asarray(truth.column("yaw_deg"))
    if noise:
        rng = np.random.default_rng(seed)
        x, y = x + rng.normal(0, noise_m, n), y + rng.normal(0, noise_m, n)
        yaw = yaw + rng.normal(0, noise_deg, n)
    return pa.table({"image": truth.column("image"), "pose": np.arange(n), "grid_i": [None] * n,
                     "grid_j": [None] * n, "x": x, "y": y, "yaw_deg": yaw % 360.0},
                    schema=POSES_CSV_SCHEMA)


def parse_queries(text: str) -> int:
    """N of a ``--queries`` value ``every:N`` (N >= 2: every N-th image becomes a query)."""
    kind, _, n = text.partition(":")
    if kind != "every" or not n.isdigit() or int(n) < 2:
        raise ValueError(f"--queries must be every:N with N >= 2 (every N-th image a query), got {text!r}")
    return int(n)


def query_mask(n: int, every: int) -> np.ndarray:
    """Which of n images are queries: every ``every``-th from image every // 2 (module doc)."""
    return np.arange(n) % every == every // 2


def _renumbered(truth: pa.Table, keep: np.ndarray) -> pa.Table:
    """The rows ``keep`` of a truth table, their poses numbered 0, 1, ... in order."""
    rows = truth.filter(pa.array(keep))
    return rows.set_column(rows.schema.get_field_index("pose"), "pose",
                           pa.array(np.arange(rows.num_rows, dtype=np.int32)))


def _place_images(names: list[str], source: Path, folder: Path, symlink: bool) -> None:
    folder.mkdir(parents=True)
    for name in names:
        if not (source / name).is_file():
            raise InputError(source / name, "image not found")
        (folder / name).symlink_to((source / name).resolve()) if symlink else shutil.copy2(source / name, folder / name)


def _truth_poses(truth: pa.Table) -> np.ndarray:
    """(n, 3) true floor poses x, y, yaw (rad) of a truth table."""
    return np.c_[np.asarray(truth.column("center_x")), np.asarray(truth.column("center_y")),
                 np.radians(np.asarray(truth.column("yaw_deg")))]


def write_queries(truth: pa.Table, capture: Capture, folder: Path, symlink: bool, provenance: dict) -> None:
    """``queries/`` of the held-out images: single-image queries with their true floor poses."""
    names = truth.column("image").to_pylist()
    _place_images(names, capture.images, folder / "images", symlink)
    write_text(folder / "camera.yaml", camera_to_yaml(capture.camera))
    write_text(folder / "poses.csv", poses_to_csv(nominal_poses(truth, False, 0.0, 0.0, 0)))
    write_parquet(truth, folder / "gt" / "cameras.parquet", stage="import_poses", params=provenance,
                  inputs={}, artifact="queries/gt/cameras.parquet")


def write_trajectory(truth: pa.Table, capture: Capture, folder: Path, symlink: bool, odometry: OdometryNoise,
                     seed: int, height_m: float, provenance: dict) -> None:
    """``trajectories/<name>/`` of the held-out frames in order (module doc): one camera."""
    names = truth.column("image").to_pylist()
    _place_images(names, capture.images, folder / "images", symlink)
    poses = _truth_poses(truth)
    odo = noisy_odometry(poses, odometry, np.random.default_rng([seed, 2]))
    write_text(folder / "camera.yaml", camera_to_yaml(capture.camera))
    write_text(folder / "rig.yaml", rig_yaml(height_m, [0.0]))
    write_text(folder / "images.csv", images_csv(pa.table({
        "image": names, "frame": pa.array(np.arange(len(names)), pa.int32()),
        "camera": pa.array(np.zeros(len(names)), pa.int32())})))
    write_text(folder / "frames.csv", frames_csv(poses, odo))
    write_parquet(truth, folder / "gt" / "cameras.parquet", stage="import_poses", params=provenance,
                  inputs={}, artifact="trajectory/gt/cameras.parquet")


def import_capture(fmt: str, src: str | Path, dataset_dir: str | Path, *, noise: bool = False,
                   noise_m: float = 0.05, noise_deg: float = 2.0, seed: int = 0, every: int = 1,
                   symlink: bool = False, queries: int = 0, trajectory: str | None = None,
                   odometry: OdometryNoise | None = None, camera_height_m: float | None = None) -> pa.Table:
    """Write dataset_dir/{images/, poses.csv, camera.yaml, gt/cameras.parquet}; returns the poses.

    ``every``: take every n-th image (shorter tests). ``queries`` N >= 2: every N-th of those
    images is held out as a query (module doc); ``trajectory``: their name as a trajectory too,
    with ``odometry`` the noise model of its odometry and ``camera_height_m`` the camera's height
    above the floor (rig.yaml). The folder is written next to its final place and renamed once it
    passes the pipeline's own dataset checks (with the default position graph), so a failed
    import leaves nothing behind.
    """
    if trajectory is not None and (queries < 2 or odometry is None or not camera_height_m):
        raise ValueError("a trajectory needs held-out queries, an odometry noise model and a camera height")
    src, out = Path(src), Path(dataset_dir)
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {FORMATS}, got {fmt!r}")
    if not src.is_dir():
        raise InputError(src, "capture folder not found")
    if out.exists():
        raise InputError(out, "already exists; choose a new dataset folder")
    capture = (read_strecha if fmt == "strecha" else read_kitti)(src)
    keep = np.arange(0, len(capture.names), every)
    capture = Capture([capture.names[i] for i in keep], capture.world_from_cam[keep],
                      capture.centres[keep], capture.up, capture.camera, capture.images)
    W, origin = level_frame(capture)
    truth_all = truth_table(capture, W, origin)
    held = query_mask(truth_all.num_rows, queries) if queries else np.zeros(truth_all.num_rows, bool)
    truth = _renumbered(truth_all, ~held)
    poses = nominal_poses(truth, noise, noise_m, noise_deg, seed)
    provenance = {"format": fmt, "every": every, "noise": noise, "noise_m": noise_m, "noise_deg": noise_deg,
                  "seed": seed, **({"queries": f"every:{queries}"} if queries else {})}
    tmp = out.with_name(f".{out.name}.importing")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        _place_images(truth.column("image").to_pylist(), capture.images, tmp / "images", symlink)
        write_text(tmp / "camera.yaml", camera_to_yaml(capture.camera))
        write_text(tmp / "poses.csv", poses_to_csv(poses))
        write_parquet(truth, tmp / "gt" / "cameras.parquet", stage="import_poses", params=provenance, inputs={},
                      artifact="gt/cameras.parquet")
        if queries:
            write_queries(_renumbered(truth_all, held), capture, tmp / "queries", symlink, provenance)
        if trajectory is not None:
            write_trajectory(_renumbered(truth_all, held), capture, tmp / "trajectories" / trajectory, symlink,
                             odometry, seed, camera_height_m,
                             {**provenance, "odometry": vars(odometry), "camera_height_m": camera_height_m})
        try:
            read_dataset(tmp / "poses.csv", tmp / "camera.yaml", tmp / "images", 4, None, PositionGraph())
            if queries:
                read_queries(tmp / "queries")
            if trajectory is not None:
                read_recording(tmp / "trajectories" / trajectory)
        except InputError as exc:  # name the dataset as it would have been, not the hidden folder
            raise InputError(src, "the imported dataset fails the pipeline's checks: "
                                  + str(exc).replace(str(tmp), str(out))) from None
        tmp.rename(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return poses


def _odometry_noise(config_path: Path) -> OdometryNoise:
    """The tracking stage's odometry noise model from a project config (validated by its schema)."""
    import yaml


    schema = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.yaml"
    if not config_path.is_file():
        raise InputError(config_path, "config not found (--config: the project's config.yaml)")
    config = yaml.safe_load(read_text(config_path))
    validate_config(config, schema)
    return OdometryNoise.from_config(config["tracking"]["odometry"])


def main(argv: list[str] | None = None) -> int:
    """The command line; an InputError becomes one message on stderr and exit status 1."""
    ap = argparse.ArgumentParser(prog="python -m landmarkdb.import_poses",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("format", choices=FORMATS, help="strecha (gt_cameras/*.camera) or kitti "
                                                    "(poses.txt, calib.txt)")
    ap.add_argument("src", help="the capture folder (images/ and the pose files)")
    ap.add_argument("dataset_dir", help="new dataset folder, e.g. data/castle")
    ap.add_argument("--noise", action="store_true",
                    help="nominal poses with seeded Gaussian noise (as odometry would give them)")
    ap.add_argument("--noise-m", type=float, default=0.05, help="position noise per axis (m; 0.05)")
    ap.add_argument("--noise-deg", type=float, default=2.0, help="heading noise (deg; 2)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the noise (0)")
    ap.add_argument("--every", type=int, default=1, help="take every n-th image (1: all)")
    ap.add_argument("--symlink", action="store_true", help="link the images instead of copying them")
    ap.add_argument("--queries", help="every:N holds every N-th image out as a query (queries/)")
    ap.add_argument("--trajectory", help="also write the held-out images, in order, as trajectories/NAME/")
    ap.add_argument("--camera-height", type=float,
                    help=f"the trajectory's camera height above the floor (m; kitti: {KITTI_CAMERA_HEIGHT_M})")
    ap.add_argument("--config", default="config.yaml",
                    help="the project config whose tracking.odometry noise model the trajectory's "
                         "odometry draws from (config.yaml)")
    args = ap.parse_args(argv)
    if args.every < 1 or args.noise_m < 0 or args.noise_deg < 0:
        ap.error("--every must be >= 1 and the noise >= 0")
    try:
        queries = parse_queries(args.queries) if args.queries else 0
    except ValueError as exc:
        ap.error(str(exc))
    if args.trajectory is not None and not queries:
        ap.error("--trajectory needs --queries every:N (the trajectory is the held-out images)")
    height = args.camera_height or (KITTI_CAMERA_HEIGHT_M if args.format == "kitti" else None)
    if args.trajectory is not None and not (height and height > 0):
        ap.error("--trajectory needs --camera-height (m, positive) for a strecha capture")
    try:
        odometry = _odometry_noise(Path(args.config)) if args.trajectory is not None else None
        poses = import_capture(args.format, args.src, args.dataset_dir, noise=args.noise,
                               noise_m=args.noise_m, noise_deg=args.noise_deg, seed=args.seed,
                               every=args.every, symlink=args.symlink, queries=queries,
                               trajectory=args.trajectory, odometry=odometry, camera_height_m=height)
    except (InputError, ConfigError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a folder without permission, a full disk: one message too
        print(f"error: {exc.filename or args.src}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    extra = (", queries/" if queries else "") + (f", trajectories/{args.trajectory}/" if args.trajectory else "")
    print(f"{args.dataset_dir}: {poses.num_rows} images, true poses in gt/cameras.parquet{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
