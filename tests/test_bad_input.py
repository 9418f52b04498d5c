"""Bad input stops the workflow at the edge of the first stage that reads it, with one message that
names the file, the row or key and what is wrong, and leaves no output of that stage behind.

Each case is a user dataset (images/, poses.csv, camera.yaml of the rendered room-tiny preset)
damaged in one way. To keep the file fast, the dataset and artifact cases run as one Snakemake
invocation with --keep-going and one target per case (so each case's job fails on its own), and
the config cases as one dry run with all bad values; a missing dataset folder, which stops
Snakemake before any job, gets a run of its own.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from conftest import copy_workflow, snakemake, user_dataset
from landmarkdb.artifacts import read_parquet
from landmarkdb.camera import Camera
from landmarkdb.classes.tables import VISIBILITY_SCHEMA
from landmarkdb.dataset import check_pose_graph, probe_image
from landmarkdb.decomposition import ALGORITHMS
from landmarkdb.errors import InputError
from landmarkdb.features import FEATURES_SCHEMA, features_table

FAST = {"features": {"chunks": 1}, "classes": {"blocks": 1}}
FEATURES_OUT = ["features.parquet", "features/chunk_0.parquet"]
CLASSES_OUT = ["classes.parquet", "visibility.parquet", "classes/block_0.parquet"]
FILTER_OUT = ["visibility_filtered.parquet", "filter_stats.parquet", "metrics/filtering.json"]


@dataclass(frozen=True)
class Case:
    damage: Callable[[Path], None]  # applied to data/<case>/
    target: str  # file under data/<case>/ the run asks for
    needles: tuple[str, ...]  # all in the failing job's error message
    absent: list[str] = field(default_factory=lambda: FEATURES_OUT)  # under data/<case>/ afterwards


# --- damage ----------------------------------------------------------------------------------
def edit_lines(path: Path, edit: Callable[[list[str]], None]) -> None:
    lines = path.read_text().splitlines()
    edit(lines)
    path.write_text("\n".join(lines) + "\n")


def set_field(line: int, column: int, value: str) -> Callable[[Path], None]:
    """Set one cell of poses.csv (line numbers as in an editor: the header is line 1)."""
    def damage(d: Path) -> None:
        def edit(lines):
            cells = lines[line - 1].split(",")
            cells[column] = value
            lines[line - 1] = ",".join(cells)
        edit_lines(d / "poses.csv", edit)
    return damage


def cut_image(d: Path) -> None:
    p = d / "images" / "p0005_h090.png"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def garble_image(d: Path) -> None:
    p = d / "images" / "p0002_h180.png"
    data = bytearray(p.read_bytes())
    data[len(data) // 2: len(data) // 2 + 64] = bytes(64)  # same length, IEND intact
    p.write_bytes(bytes(data))


def empty_image(d: Path) -> None:
    (d / "images" / "p0009_h000.png").write_bytes(b"")


def text_as_image(d: Path) -> None:
    (d / "images" / "p0003_h000.png").write_text("this is not an image\n")


def extra_file(d: Path) -> None:
    (d / "images" / "notes.txt").write_text("taken on a Tuesday\n")


def wrong_size(d: Path) -> None:
    p = d / "images" / "p0006_h270.png"
    cv2.imwrite(str(p), cv2.resize(cv2.imread(str(p)), (160, 120)))


def missing_image(d: Path) -> None:
    (d / "images" / "p0007_h180.png").unlink()


def unlisted_image(d: Path) -> None:
    edit_lines(d / "poses.csv", lambda lines: lines.pop())  # p0011_h270.png, the last row


def duplicate_row(d: Path) -> None:
    edit_lines(d / "poses.csv", lambda lines: lines.append(lines[9]))


def camera_without(key: str) -> Callable[[Path], None]:
    def damage(d: Path) -> None:
        doc = yaml.safe_load((d / "camera.yaml").read_text())
        del doc[key]
        (d / "camera.yaml").write_text(yaml.safe_dump(doc))
    return damage


def camera_with(key: str, value: float) -> Callable[[Path], None]:
    def damage(d: Path) -> None:
        doc = yaml.safe_load((d / "camera.yaml").read_text())
        doc[key] = value
        (d / "camera.yaml").write_text(yaml.safe_dump(doc))
    return damage


def empty_dataset(d: Path) -> None:
    for p in (d / "images").iterdir():
        p.unlink()
    edit_lines(d / "poses.csv", lambda lines: lines.__delitem__(slice(1, None)))


def isolated_pose(d: Path) -> None:
    """Pose 11 (grid cell (3, 2), lines 46-49) typed as cell (9, 9)."""
    def edit(lines):
        for n in range(45, 49):
            cells = lines[n].split(",")
            cells[2:4] = ["9", "9"]
            lines[n] = ",".join(cells)
    edit_lines(d / "poses.csv", edit)


# --- users' own intermediate artifacts ---------------------------------------------------------
def user_features(d: Path) -> pa.Table:
    """A small valid features table: three random keypoints in every image of poses.csv."""
    rng = np.random.default_rng(0)
    names = [line.split(",")[0] for line in (d / "poses.csv").read_text().splitlines()[1:]]
    kp = np.c_[rng.uniform(0, 320, (3, 2)), np.full((3, 4), 1.0)]
    return pa.concat_tables([features_table(n, kp, rng.integers(0, 256, (3, 128), dtype=np.uint8))
                             for n in names])


def place_upstream(d: Path, artifacts: dict[str, pa.Table | str]) -> None:
    """Write artifacts the user made elsewhere, each newer than the dataset, the workflow's code and
    the artifacts before it, so Snakemake takes them as they are."""
    t0 = time.time()
    for n, (name, content) in enumerate(artifacts.items(), start=1):
        p = d / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            p.write_text(content)
        else:
            pq.write_table(content, p)
        os.utime(p, (t0 + 10 * n, t0 + 10 * n))


def features_with(edit: Callable[[pa.Table], pa.Table]) -> Callable[[Path], None]:
    def damage(d: Path) -> None:
        place_upstream(d, {"features.parquet": edit(user_features(d))})
    return damage


def visibility_with(table: pa.Table) -> Callable[[Path], None]:
    def damage(d: Path) -> None:
        place_upstream(d, {"features.parquet": user_features(d),
                           "classes.parquet": pa.table({"image": ["unused"]}),
                           "metrics/classes.json": "{}\n",
                           "visibility.parquet": table})
    return damage


def short_descriptors(t: pa.Table) -> pa.Table:
    col = pa.array([[1] * 64] * t.num_rows, pa.list_(pa.int64()))
    return t.set_column(t.column_names.index("descriptor"), "descriptor", col)


# --- hardening: encodings, bounded parsing, contradictions, links, tampering ---------
def latin1_poses(d: Path) -> None:
    p = d / "poses.csv"
    lines = p.read_text().splitlines()
    lines[3] = lines[3].replace(".png", "_caf\u00e9.png", 1)
    p.write_bytes(("\n".join(lines) + "\n").encode("latin-1"))


def bom_and_blank_lines(d: Path) -> None:
    """A UTF-8 BOM, two blank lines after line 3, and a bad value on (what is then) line 8."""
    lines = (d / "poses.csv").read_text().splitlines()
    cells = lines[5].split(",")
    cells[4] = "two"
    lines[5] = ",".join(cells)
    lines[3:3] = ["", ""]
    (d / "poses.csv").write_bytes(b"\xef\xbb\xbf" + ("\n".join(lines) + "\n").encode())


def camera_text(text: str) -> Callable[[Path], None]:
    def damage(d: Path) -> None:
        (d / "camera.yaml").write_text(text)
    return damage


GOOD_CAMERA = "model: PINHOLE\nwidth: 320\nheight: 240\nfx: 277.1\nfy: 277.1\ncx: 159.5\ncy: 119.5\n"
BILLION_LAUGHS = ('a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
                  + "".join(f"{c}: &{c} [{','.join(['*' + p] * 9)}]\n"
                            for p, c in zip("abcdefgh", "bcdefghi")))


def huge_png(d: Path) -> None:
    """A PNG header that says 40000 x 40000 px (no image data needed to say so)."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    ihdr = struct.pack(">IIBBBBB", 40000, 40000, 8, 0, 0, 0, 0)
    (d / "images" / "p0004_h000.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
                                                 + chunk(b"IEND", b""))


def dangling_link(d: Path) -> None:
    p = d / "images" / "p0008_h090.png"
    p.unlink()
    p.symlink_to(d / "nowhere.png")


def moved_pose(d: Path) -> None:
    """Pose 11 (lines 46-49, grid cell (3, 2)) typed 3 m away from its cell."""
    def edit(lines):
        for n in range(45, 49):
            cells = lines[n].split(",")
            cells[4] = str(float(cells[4]) + 3.0)
            lines[n] = ",".join(cells)
    edit_lines(d / "poses.csv", edit)


def output_link_out(d: Path) -> None:
    """data/<case>/features is a link to a folder outside the project."""
    (d / "features").symlink_to(d.parents[1] / "outside")


def tampered_features(d: Path) -> None:
    """A features.parquet of the pipeline's own (with provenance and digest), half its rows
    deleted afterwards with the metadata kept."""
    from landmarkdb.artifacts import write_parquet

    p = d / "features.parquet"
    place_upstream(d, {"features.parquet": user_features(d)})
    mtime = p.stat().st_mtime
    write_parquet(user_features(d), p, stage="features", params={}, inputs={})
    table = pq.read_table(p)
    pq.write_table(table.slice(0, table.num_rows // 2), p)  # schema metadata (provenance) kept
    os.utime(p, (mtime, mtime))


CASES = {
    "truncated-image": Case(cut_image, "features.parquet",
                            ("images/p0005_h090.png: is truncated or corrupt",)),
    "corrupt-image": Case(garble_image, "features.parquet",
                          ("images/p0002_h180.png: is truncated or corrupt (PNG check:",)),
    "zero-byte-image": Case(empty_image, "features.parquet",
                            ("images/p0009_h000.png: is empty (0 bytes)",)),
    "text-file-as-image": Case(text_as_image, "features.parquet",
                               ("images/p0003_h000.png: is not a PNG or JPEG image",)),
    "non-image-file": Case(extra_file, "features.parquet",
                           ("images/notes.txt: is not listed in", "poses.csv")),
    "wrong-image-size": Case(wrong_size, "features.parquet",
                             ("images/p0006_h270.png: is 160x120 px but camera.yaml says 320x240",)),
    "missing-image": Case(missing_image, "features.parquet",
                          ("poses.csv: line 32: image 'p0007_h180.png' is not in",)),
    "unlisted-image": Case(unlisted_image, "features.parquet",
                           ("images/p0011_h270.png: is not listed in", "poses.csv")),
    "duplicate-row": Case(duplicate_row, "features.parquet",
                          ("poses.csv: line 50: image 'p0002_h000.png' is listed twice (first on line 10)",)),
    "duplicate-image-name": Case(set_field(11, 0, "p0002_h000.png"), "features.parquet",
                                 ("poses.csv: line 11: image 'p0002_h000.png' is listed twice",)),
    "non-numeric-value": Case(set_field(5, 4, "two"), "features.parquet",
                              ("poses.csv: line 5: column 'x' must be a number, got 'two'",)),
    "nan-value": Case(set_field(6, 6, "nan"), "features.parquet",
                      ("poses.csv: line 6: column 'yaw_deg' is not finite",)),
    "non-integer-grid-index": Case(set_field(7, 2, "1.5"), "features.parquet",
                                   ("poses.csv: line 7: column 'grid_i' must be an integer, got '1.5'",)),
    "pose-without-neighbour": Case(isolated_pose, "features.parquet",
                                   ("poses.csv: line 46: pose 11 at grid cell (9, 9) has no neighbour "
                                    "in the 4-connected pose graph",)),
    "camera-without-focal-length": Case(camera_without("fx"), "features.parquet",
                                        ("camera.yaml: key 'fx' is missing",)),
    "camera-zero-focal-length": Case(camera_with("fy", 0), "features.parquet",
                                     ("camera.yaml: key 'fy' must be positive, got 0",)),
    "camera-negative-focal-length": Case(camera_with("fx", -277.1), "features.parquet",
                                         ("camera.yaml: key 'fx' must be positive, got -277.1",)),
    "empty-dataset": Case(empty_dataset, "features.parquet",
                          ("poses.csv: no rows: the dataset is empty",)),
    "features-missing-column": Case(features_with(lambda t: t.drop(["descriptor"])), "classes.parquet",
                                    ("features.parquet: missing column(s) descriptor",), CLASSES_OUT),
    "features-wrong-type": Case(features_with(short_descriptors), "classes.parquet",
                                ("features.parquet: column 'descriptor' has type list<element: int64>, "
                                 "which cannot be read as fixed_size_list<item: uint8>[128]",),
                                CLASSES_OUT),
    "visibility-missing-column": Case(visibility_with(pa.table({"pose": pa.array([0, 1], pa.int32())})),
                                      "visibility_filtered.parquet",
                                      ("visibility.parquet: missing column(s) class",), FILTER_OUT),
    "visibility-wrong-type": Case(visibility_with(pa.table({"pose": ["0", "one"], "class": [1, 2]})),
                                  "visibility_filtered.parquet",
                                  ("visibility.parquet: column 'pose' has type string, which cannot be "
                                   "read as int32",), FILTER_OUT),
    "visibility-unknown-pose": Case(visibility_with(pa.table({"pose": [0, 99], "class": [1, 2]})),
                                    "visibility_filtered.parquet",
                                    ("visibility.parquet: column 'pose' holds ids that are not in "
                                     "poses.csv",), FILTER_OUT),
    # hardening
    "latin1-poses": Case(latin1_poses, "features.parquet",
                         ("poses.csv: line 4: byte 0xe9 is not UTF-8; save the file as UTF-8",)),
    "bom-and-blank-lines": Case(bom_and_blank_lines, "features.parquet",
                                ("poses.csv: line 8: column 'x' must be a number, got 'two'",)),
    "pose-id-out-of-range": Case(set_field(9, 1, str(2**70)), "features.parquet",
                                 ("poses.csv: line 9: column 'pose' = 1180591620717411303424 is out of "
                                  "range (-2147483648..2147483647)",)),
    "unbounded-value": Case(set_field(5, 4, "9" * 100_000 + "x"), "features.parquet",
                            ("poses.csv: line 5: column 'x' must be a number, got '99999",
                             "... (100003 characters)")),
    "pose-far-from-its-cell": Case(moved_pose, "features.parquet",
                                   ("poses.csv: line 46: pose 11 at (5.75, 2) is 3 m from the nominal "
                                    "position (2.75, 2) of its grid cell (3, 2), more than "
                                    "pose_graph.max_grid_offset = 0.5 x the 0.25 m grid spacing",)),
    "camera-billion-laughs": Case(camera_text(BILLION_LAUGHS), "features.parquet",
                                  ("camera.yaml: line 1: YAML anchors and aliases (&name, *name) are not "
                                   "allowed here",)),
    "camera-duplicate-key": Case(camera_text(GOOD_CAMERA + "fx: 300\n"), "features.parquet",
                                 ("camera.yaml: line 8: key 'fx' is given twice (first on line 4)",)),
    "camera-unknown-key": Case(camera_text(GOOD_CAMERA + "k1: 0.1\n"), "features.parquet",
                               ("camera.yaml: unknown key(s) 'k1' (allowed: model, width, height, fx, "
                                "fy, cx, cy)",)),
    "camera-huge-principal-point": Case(camera_text(GOOD_CAMERA.replace("cx: 159.5", "cx: 1e+308")),
                                        "features.parquet",
                                        ("camera.yaml: key 'cx' must lie inside the image (-0.5 .. width "
                                         "- 0.5 = 319.5 px), got 1e+308",)),
    "huge-png": Case(huge_png, "features.parquet",
                     ("images/p0004_h000.png: is 40000x40000 px but camera.yaml says 320x240",)),
    "dangling-image-link": Case(dangling_link, "features.parquet",
                                ("images/p0008_h090.png: is a link to", "nowhere.png', which does not "
                                 "exist")),
    "output-link-out": Case(output_link_out, "features.parquet",
                            ("features/chunk_0.parquet: output path resolves to", "/outside/chunk_0.parquet, "
                             "outside data/ or reports/"), ["features.parquet"]),
    "tampered-features": Case(tampered_features, "classes.parquet",
                              ("features.parquet: was modified after it was written (its content does "
                               "not match the digest in its provenance); make it again with: snakemake "
                               "--cores 2 --forcerun data/tampered-features/features.parquet --config "
                               "dataset=tampered-features",), CLASSES_OUT),
}


@pytest.fixture(scope="module")
def repo(tmp_path_factory) -> Path:
    root = copy_workflow(tmp_path_factory.mktemp("bad") / "repo")
    (root / "fast.yaml").write_text(yaml.safe_dump(FAST))
    return root


@pytest.fixture(scope="module")
def bad_run(repo, tiny_dataset):
    """All dataset and artifact cases in one run; returns (CompletedProcess, {case: failed logs})."""
    (repo / "outside").mkdir()  # no stage may write here
    for name, case in CASES.items():
        case.damage(user_dataset(tiny_dataset, repo / "data" / name))
    targets = [f"data/{name}/{case.target}" for name, case in CASES.items()]
    run = snakemake(repo, "--cores", "2", "--keep-going", *targets, "--configfile", "fast.yaml",
                    "--config", "dataset=room-tiny")
    # each failed job is reported as "Error in rule <rule>: ... log: <path> (check log file(s) ...)"
    failed = re.findall(r"Error in rule \w+:.*?log: (\S+)", run.stdout + run.stderr, flags=re.S)
    by_case: dict[str, list[Path]] = {}
    for log in failed:
        by_case.setdefault(log.split("/")[1], []).append(repo / log)
    return run, by_case


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_stops_with_a_message(bad_run, repo, name):
    run, failed = bad_run
    case = CASES[name]
    assert run.returncode != 0
    assert failed.get(name), f"no job of {name} failed:\n{run.stdout[-3000:]}{run.stderr[-3000:]}"
    for log in failed[name]:
        text = log.read_text()
        errors = [line for line in text.splitlines() if " ERROR " in line]
        assert len(errors) == 1, text  # one message, not a traceback
        assert "Traceback" not in text
        for needle in case.needles:
            assert needle in errors[0], errors[0]
        assert errors[0].split(" ERROR ", 1)[1] in run.stderr  # also on the terminal
    for rel in case.absent:
        assert not (repo / "data" / name / rel).exists(), rel
    assert not list((repo / "outside").iterdir()), "a stage wrote outside data/ and reports/"
    leftovers = [p.name for p in (repo / "data" / name).rglob("*.tmp")]
    assert not leftovers, leftovers  # no half-written file of an atomic writer


@pytest.mark.slow
def test_missing_dataset_folder_is_named(repo):
    run = snakemake(repo, "--cores", "2", "features", "--config", "dataset=nowhere")
    out = run.stdout + run.stderr
    assert run.returncode != 0
    assert "Missing input files for rule features_chunk" in out
    assert "data/nowhere/poses.csv" in out and "data/nowhere/camera.yaml" in out
    assert not (repo / "data" / "nowhere").exists()


CONFIG_CASES = {  # each case sets another key, so one run reports them all
    "k-below-1": ({"regions": {"k": [4, 0]}}, "regions.k.1: 0 is less than the minimum of 1"),
    "regions-eps-negative": ({"regions": {"eps": [-1]}}, "regions.eps.0: -1 is less than the minimum of 0"),
    "classes-eps-zero": ({"classes": {"eps": 0}}, "classes.eps: 0 is less than the minimum of 1"),
    "tau-negative": ({"classes": {"tau": -5}}, "classes.tau: -5 is less than or equal to the minimum of 0"),
    "threshold-negative": ({"poses": {"pairs": {"threshold_px": -1.0}}},
                           "poses.pairs.threshold_px: -1.0 is less than or equal to the minimum of 0"),
    "min-poses-negative": ({"filter": {"min_poses": -3}},
                           "filter.min_poses: -3 is less than the minimum of 1"),
    "delta-negative": ({"regions": {"delta": -1}}, "regions.delta: -1 is less than the minimum of 0"),
    "string-for-number": ({"poses": {"pairs": {"confidence": "high"}}},
                          "poses.pairs.confidence: 'high' is not of type 'number'"),
    "string-for-integer": ({"filter": {"block": "3"}}, "filter.block: '3' is not of type 'integer'"),
    "unknown-algorithm": ({"regions": {"algorithms": ["B.3"]}}, "regions.algorithms.0: 'B.3' is not one of"),
    "zero-chunks": ({"features": {"chunks": 0}}, "features.chunks: 0 is less than the minimum of 1"),
}


def merged(overlays: list[dict]) -> dict:
    out: dict = {}
    for overlay in overlays:
        for key, value in overlay.items():
            out[key] = merged([out[key], value]) if isinstance(value, dict) and key in out else value
    return out


@pytest.fixture(scope="module")
def config_run(repo):
    """A dry run with every bad config value at once (through a --configfile overlay)."""
    (repo / "bad_config.yaml").write_text(yaml.safe_dump(merged([o for o, _ in CONFIG_CASES.values()])))
    return snakemake(repo, "-n", "--configfile", "bad_config.yaml", "--config", "dataset=room-tiny")


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CONFIG_CASES))
def test_bad_config_value_is_named(config_run, name):
    out = config_run.stdout + config_run.stderr
    assert config_run.returncode != 0
    assert "invalid configuration" in out and CONFIG_CASES[name][1] in out, out[-3000:]


def test_schema_names_exactly_the_registered_algorithms():
    schema = yaml.safe_load((Path(__file__).parents[1] / "workflow/schemas/config.schema.yaml").read_text())
    assert schema["properties"]["regions"]["properties"]["algorithms"]["items"]["enum"] == list(ALGORITHMS)


# --- the readers behind the messages, on their own ----------------------------------------------
def test_probe_image_finds_a_cut_jpeg(tmp_path):
    cam = Camera(64, 48, 50.0, 50.0, 31.5, 23.5)
    img = np.random.default_rng(1).integers(0, 255, (48, 64), dtype=np.uint8)
    good = tmp_path / "a.jpg"
    cv2.imwrite(str(good), img)
    probe_image(good, cam)
    data = good.read_bytes()
    (tmp_path / "cut.jpg").write_bytes(data[: len(data) // 2])
    probe_image(tmp_path / "cut.jpg", cam, verify=False)  # the header alone looks fine
    with pytest.raises(InputError, match="cut.jpg: is truncated"):
        probe_image(tmp_path / "cut.jpg", cam)


def test_read_parquet_casts_to_the_schema_where_values_fit(tmp_path):
    p = tmp_path / "vis.parquet"
    pq.write_table(pa.table({"pose": pa.array([3, 4], pa.int64()), "class": [7.0, 8.0]}), p)
    t = read_parquet(p, ["pose", "class"], VISIBILITY_SCHEMA)
    assert t.schema.types == [pa.int32(), pa.int32()] and t.column("class").to_pylist() == [7, 8]
    pq.write_table(pa.table({"pose": [3, 2**40], "class": [7, 8]}), p)
    with pytest.raises(InputError, match="vis.parquet: column 'pose' has type int64, which cannot be "
                                         "read as int32"):
        read_parquet(p, ["pose", "class"], VISIBILITY_SCHEMA)
    d = tmp_path / "f.parquet"
    pq.write_table(pa.table({"descriptor": [[1] * 128]}), d)  # a plain list of 128 int64
    assert read_parquet(d, ["descriptor"], FEATURES_SCHEMA).schema.field("descriptor").type == \
        FEATURES_SCHEMA.field("descriptor").type


def test_pose_graph_check_allows_one_pose_and_diagonal_neighbours_under_8():
    def poses(cells):
        return pa.table({"pose": pa.array(range(len(cells)), pa.int32()),
                         "grid_i": pa.array([c[0] for c in cells], pa.int32()),
                         "grid_j": pa.array([c[1] for c in cells], pa.int32()),
                         "x": [float(c[0]) for c in cells], "y": [float(c[1]) for c in cells]})

    check_pose_graph(poses([(5, 5)]), 4, "poses.csv")  # a single pose is a valid dataset
    diagonal = poses([(0, 0), (1, 1)])
    check_pose_graph(diagonal, 8, "poses.csv")
    with pytest.raises(InputError, match=r"line 2: pose 0 at grid cell \(0, 0\) has no neighbour in "
                                         r"the 4-connected pose graph \(and 1 more such poses\)"):
        check_pose_graph(diagonal, 4, "poses.csv")
