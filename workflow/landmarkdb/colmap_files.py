"""Structural checks of a COLMAP sparse model's files before pycolmap reads them.

pycolmap trusts the record counts and lengths in a model's files: a cut ``images.bin`` makes it
fail deep inside (``unordered_map::at``) or read past the end forever, a cut ``cameras.txt``
gives a camera with missing parameters. :func:`check_model_files` walks every record of
``cameras``, ``images``, ``points3D``, ``rigs`` and ``frames`` (binary or text) against the file's
size, never reading past its end, and checks that images name known cameras, frames known rigs
and tracks known images. Any problem is an InputError naming the file and the record.

Binary layouts (little endian), as COLMAP 3.12 / pycolmap 4 write them:

- cameras: u64 n; per camera u32 id, i32 model, u64 width, u64 height, f64 params[model]
- images: u64 n; per image u32 id, f64 q[4], f64 t[3], u32 camera_id, name\\0, u64 m,
  m x (f64 x, f64 y, u64 point3D_id)
- points3D: u64 n; per point u64 id, f64 xyz[3], u8 rgb[3], f64 error, u64 m,
  m x (u32 image_id, u32 point2D_idx)
- rigs: u64 n; per rig u32 id, u32 sensors, [i32 type, u32 id],
  (sensors - 1) x (i32 type, u32 id, u8 has_pose, [f64 pose[7]])
- frames: u64 n; per frame u32 id, u32 rig_id, f64 pose[7], u32 m, m x (i32 type, u32 sensor_id, u64 data_id)
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import pycolmap

from .errors import InputError, shown

PARTS = ("cameras", "images", "points3D", "rigs", "frames")
_REQUIRED = ("cameras", "images", "points3D")  # rigs and frames are optional (older COLMAP)
_CAMERA = pycolmap.SensorType.CAMERA.value


def num_params(model: str | int) -> int | None:
    """Number of intrinsic parameters of a COLMAP camera model (by name or id); None if unknown."""
    try:
        ids = pycolmap.CameraModelId
        mid = ids.__members__[model] if isinstance(model, str) else ids(model)
        if mid.name == "INVALID":
            return None
        return len(pycolmap.Camera.create_from_model_id(1, mid, 1.0, 1, 1).params)
    except (KeyError, ValueError, TypeError, RuntimeError):
        return None


class _Reader:
    """Reads fixed-size fields from a file's bytes, never past the end (an InputError instead)."""

    def __init__(self, path: Path):
        self.path, self.data, self.pos = path, path.read_bytes(), 0

    def take(self, fmt: str, what: str) -> tuple:
        size = struct.calcsize("<" + fmt)
        if self.pos + size > len(self.data):
            raise InputError(self.path, f"{what}: the file ends after {len(self.data)} bytes "
                                        "(cut short, or its record counts are wrong)")
        out = struct.unpack_from("<" + fmt, self.data, self.pos)
        self.pos += size
        return out

    def count(self, what: str, min_record: int) -> int:
        """A u64 record count, checked against the bytes left (at least ``min_record`` each)."""
        (n,) = self.take("Q", what)
        if n * min_record > len(self.data) - self.pos:
            raise InputError(self.path, f"{what}: says {n} records, but only "
                                        f"{len(self.data) - self.pos} bytes follow (cut short?)")
        return n

    def name(self, what: str) -> str:
        end = self.data.find(b"\0", self.pos)
        if end < 0:
            raise InputError(self.path, f"{what}: the image name runs to the end of the file (cut short?)")
        raw, self.pos = self.data[self.pos:end], end + 1
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(self.path, f"{what}: image name {shown(raw)} is not UTF-8") from None

    def done(self) -> None:
        if self.pos != len(self.data):
            raise InputError(self.path, f"{len(self.data) - self.pos} bytes left over after the last "
                                        "record (the record counts are wrong)")


def _binary(model: Path) -> dict[str, set]:
    ids: dict[str, set] = {}
    r = _Reader(model / "cameras.bin")
    ids["cameras"] = set()
    for k in range(r.count("header", 24)):
        cid, mid, _, _ = r.take("IiQQ", f"camera record {k}")
        n = num_params(mid)
        if n is None:
            raise InputError(r.path, f"camera {cid}: unknown camera model id {mid}")
        r.take(f"{n}d", f"camera {cid}")
        ids["cameras"].add(cid)
    r.done()
    r = _Reader(model / "images.bin")
    ids["images"] = set()
    for k in range(r.count("header", 69)):
        iid, *_, cam = r.take("I7dI", f"image record {k}")
        name = r.name(f"image {iid}")
        m = r.count(f"image {iid} ({shown(name)}): points", 24)
        r.take(f"{24 * m}x", f"image {iid}")
        if cam not in ids["cameras"]:
            raise InputError(r.path, f"image {iid} ({shown(name)}): camera {cam} is not in cameras.bin")
        ids["images"].add(iid)
    r.done()
    r = _Reader(model / "points3D.bin")
    for k in range(r.count("header", 51)):
        pid, *_, m = r.take("Q3d3BdQ", f"point record {k}")
        if m * 8 > len(r.data) - r.pos:
            raise InputError(r.path, f"point {pid}: a track of {m} observations runs past the end of "
                                     "the file (cut short?)")
        track = struct.unpack_from(f"<{2 * m}I", r.data, r.pos)
        r.pos += 8 * m
        missing = set(track[::2]) - ids["images"]
        if missing:
            raise InputError(r.path, f"point {pid}: image {min(missing)} of its track is not in images.bin")
    r.done()
    if (model / "rigs.bin").exists():
        r = _Reader(model / "rigs.bin")
        ids["rigs"] = set()
        for k in range(r.count("header", 8)):
            rid, sensors = r.take("II", f"rig record {k}")
            if sensors:
                r.take("iI", f"rig {rid}: reference sensor")
            for s in range(max(sensors - 1, 0)):
                *_, has_pose = r.take("iIB", f"rig {rid}: sensor {s + 1}")
                if has_pose:
                    r.take("7d", f"rig {rid}: sensor {s + 1} pose")
            ids["rigs"].add(rid)
        r.done()
    if (model / "frames.bin").exists():
        r = _Reader(model / "frames.bin")
        framed = set()
        for k in range(r.count("header", 68)):
            fid, rid, *_ = r.take("II7d", f"frame record {k}")
            (m,) = r.take("I", f"frame {fid}")
            data = r.take("iIQ" * m, f"frame {fid}: data ids")
            framed |= {d for t, d in zip(data[::3], data[2::3]) if t == _CAMERA}
            if "rigs" in ids and rid not in ids["rigs"]:
                raise InputError(r.path, f"frame {fid}: rig {rid} is not in rigs.bin")
        r.done()
        _all_framed(r.path, ids["images"], framed)
    return ids


def _all_framed(path: Path, images: set, framed: set) -> None:
    missing = images - framed
    if missing:
        raise InputError(path, f"image {min(missing)} (and {len(missing) - 1} more) is in no frame "
                               "(cut short, or not of the same model?)")


def _numbers(path: Path, line: int, tokens: list[str], kinds: str) -> None:
    """Each token parses as its kind: i (integer) or f (number)."""
    for tok, kind in zip(tokens, kinds):
        try:
            int(tok) if kind == "i" else float(tok)
        except ValueError:
            what = "an integer" if kind == "i" else "a number"
            raise InputError(path, f"line {line}: {shown(tok)} is not {what}") from None


def _data_lines(path: Path) -> list[tuple[int, str]]:
    text = path.read_text(encoding="utf-8", errors="replace")
    return [(n, s) for n, s in enumerate(text.splitlines(), start=1) if s.strip() and not s.startswith("#")]


def _text(model: Path) -> None:
    p = model / "cameras.txt"
    cameras = set()
    for n, s in _data_lines(p):
        t = s.split()
        want = num_params(t[1]) if len(t) > 1 else None
        if want is None:
            raise InputError(p, f"line {n}: unknown camera model {shown(t[1] if len(t) > 1 else s)}")
        if len(t) != 4 + want:
            raise InputError(p, f"line {n}: {t[1]} needs ID, MODEL, WIDTH, HEIGHT and {want} "
                                f"parameters, the line has {len(t)} fields (cut short?)")
        _numbers(p, n, [t[0], *t[2:]], "iii" + "f" * want)
        cameras.add(int(t[0]))
    p = model / "images.txt"
    images = set()
    lines = p.read_text(encoding="utf-8", errors="replace").split("\n")
    if lines and lines[-1] == "":
        lines.pop()  # the final newline
    n = 0
    while n < len(lines):
        s = lines[n]
        n += 1
        if not s.strip() or s.startswith("#"):
            continue
        t = s.split(maxsplit=9)
        if len(t) < 10:
            raise InputError(p, f"line {n}: an image needs IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, "
                                f"CAMERA_ID, NAME; the line has {len(t)} fields (cut short?)")
        _numbers(p, n, t[:9], "i" + "f" * 7 + "i")
        if int(t[8]) not in cameras:
            raise InputError(p, f"line {n}: camera {t[8]} is not in cameras.txt")
        images.add(int(t[0]))
        if n >= len(lines):
            raise InputError(p, f"line {n}: image {t[0]} has no POINTS2D line after it (cut short?)")
        points = lines[n].split()
        n += 1
        if len(points) % 3:
            raise InputError(p, f"line {n}: POINTS2D must be triples X, Y, POINT3D_ID; the line has "
                                f"{len(points)} fields (cut short?)")
        _numbers(p, n, points, "ffi" * (len(points) // 3))
    p = model / "points3D.txt"
    for n, s in _data_lines(p):
        t = s.split()
        if len(t) < 8 or (len(t) - 8) % 2:
            raise InputError(p, f"line {n}: a point needs POINT3D_ID, X, Y, Z, R, G, B, ERROR and "
                                f"pairs IMAGE_ID, POINT2D_IDX; the line has {len(t)} fields (cut short?)")
        _numbers(p, n, t, "ifffiiif" + "ii" * ((len(t) - 8) // 2))
    p = model / "rigs.txt"
    rigs = set()
    if p.exists():
        for n, s in _data_lines(p):
            t = s.split()
            if len(t) < 2 or not (t[0].isdigit() and t[1].isdigit()):
                raise InputError(p, f"line {n}: a rig needs RIG_ID, NUM_SENSORS (cut short?)")
            k, left = 2 + 2 * (int(t[1]) > 0), int(t[1]) - 1
            while left > 0 and k + 3 <= len(t):
                k, left = k + 3 + 7 * (t[k + 2] == "1"), left - 1
            if len(t) != k or left > 0:
                raise InputError(p, f"line {n}: rig {t[0]} has {t[1]} sensors, but its line has "
                                    f"{len(t)} fields (cut short?)")
            rigs.add(int(t[0]))
    p = model / "frames.txt"
    if p.exists():
        framed = set()
        for n, s in _data_lines(p):
            t = s.split()
            if len(t) < 10 or not t[9].isdigit() or len(t) != 10 + 3 * int(t[9]):
                raise InputError(p, f"line {n}: a frame needs FRAME_ID, RIG_ID, 7 pose values, "
                                    "NUM_DATA_IDS and that many triples (cut short?)")
            _numbers(p, n, t[:10], "ii" + "f" * 7 + "i")
            if int(t[1]) not in rigs:
                raise InputError(p, f"line {n}: rig {t[1]} is not in rigs.txt")
            framed |= {int(d) for kind, d in zip(t[10::3], t[12::3]) if kind == "CAMERA" and d.isdigit()}
        _all_framed(p, images, framed)


def check_model_files(model_dir: str | os.PathLike) -> None:
    """Check the files of a COLMAP model folder, binary (preferred, as pycolmap) or text."""
    model = Path(model_dir)
    for ext, check in ((".bin", _binary), (".txt", _text)):
        if all((model / f"{part}{ext}").is_file() for part in _REQUIRED):
            check(model)
            return
    raise InputError(model, "holds no COLMAP model: needs cameras, images and points3D as .bin or .txt")
