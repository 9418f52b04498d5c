"""Hardening of the surfaces beside the dataset: the query set's poses.csv, a recorded
trajectory's files, the importers of captures with known poses, digests bound to an artifact's
path and its job's config, and an audit that is safe on a dataset someone sent.

Unit-level on small synthetic tables and on copies of ../shared/real (skipped without them); the
end-to-end cases on a copy of the room-tiny run are marked slow.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pyarrow as pa
import pytest
import yaml

from conftest import snakemake
from landmarkdb import audit as audit_mod
from landmarkdb import stage
from landmarkdb.artifacts import provenance, read_parquet, record_digest, verify_file, write_parquet, write_text
from landmarkdb.binding import config_mismatch, config_record, dataset_key, job_config
from landmarkdb.errors import InputError
from landmarkdb.import_poses import main as import_main
from landmarkdb.localize.queries import read_queries
from landmarkdb.tracking.recording import frames_csv, images_csv, read_recording, rig_yaml
from test_import_poses import REAL

# --- the query set's poses.csv -------------------------------------------------------------------
QUERY_ROWS = ["image,pose,x,y,yaw_deg", "a.png,0,1.0,2.0,0", "b.png,0,1.0,2.0,90", "c.png,1,3.0,1.0,45"]


@pytest.fixture
def queries(tmp_path) -> Path:
    folder = tmp_path / "queries"
    (folder / "images").mkdir(parents=True)
    for name in ("a.png", "b.png", "c.png"):
        (folder / "images" / name).write_bytes(b"x")
    (folder / "poses.csv").write_text("\n".join(QUERY_ROWS) + "\n")
    return folder


def test_query_poses_are_read_like_a_dataset(queries):
    assert read_queries(queries).protocol == ["rig", "single"]
    (queries / "poses.csv").write_bytes(b"\xef\xbb\xbf" + "\n\n".join(QUERY_ROWS).encode() + b"\n")
    q = read_queries(queries)  # a BOM and blank lines are fine
    assert q.images == ["a.png", "b.png", "c.png"] and np.allclose(q.offset_deg, [0, 90, 0])


@pytest.mark.parametrize("rows,needle", [
    ([*QUERY_ROWS[:3], "c.png,1,3.0,1.0,45\xe9"], "poses.csv: line 4: byte 0xe9 is not UTF-8"),
    ([QUERY_ROWS[0], "", "", "a.png,0,x,2.0,0"], "poses.csv: line 4: column 'x' must be a number, got 'x'"),
    ([QUERY_ROWS[0], "../../etc/passwd,0,1,2,0"],
     "poses.csv: line 2: column 'image': '../../etc/passwd' is not a plain file name inside"),
    ([QUERY_ROWS[0], "/etc/passwd,0,1,2,0"], "line 2: column 'image': '/etc/passwd' is not a plain file name"),
    ([*QUERY_ROWS[:2], "b.png,0,1.5,2.0,90"],
     "line 3: query pose 0 is at (1.5, 2) but at (1, 2) on line 2: the images of one query are taken "
     "at one position"),
    ([*QUERY_ROWS[:2], "a.png,1,1.0,2.0,0"], "line 3: image 'a.png' is listed twice (first on line 2)"),
    ([QUERY_ROWS[0], "a.png,0,nan,2.0,0"], "line 2: column 'x' is not finite ('nan')"),
    ([QUERY_ROWS[0], "a.png,0,1.0,inf,0"], "line 2: column 'y' is not finite ('inf')"),
    ([QUERY_ROWS[0], "a.png,0,1e300,2.0,0"], "line 2: column 'x' = 1e+300 is out of range"),
    ([QUERY_ROWS[0], "a.png,99999999999,1,2,0"], "line 2: column 'pose' = 99999999999 is out of range"),
    ([QUERY_ROWS[0], "gone.png,0,1,2,0"], "line 2: image 'gone.png' is not in"),
    ([QUERY_ROWS[0], f"{'a' * 500}.png,0,1,2,0"], "... (506 characters)"),
])
def test_bad_query_poses_name_file_line_and_value(queries, rows, needle):
    (queries / "poses.csv").write_bytes("\n".join(rows).encode("latin-1") + b"\n")
    with pytest.raises(InputError) as exc:
        read_queries(queries)
    assert str(exc.value).startswith(str(queries / "poses.csv")) and needle in str(exc.value)
    assert len(str(exc.value)) < 400  # the echo of a value is capped


# --- a recorded trajectory -----------------------------------------------------------------------
@pytest.fixture
def recording(tmp_path) -> Path:
    """A synthetic two-camera recording of four frames (image files are placeholders)."""
    folder = tmp_path / "walk"
    (folder / "images").mkdir(parents=True)
    truth = np.c_[np.arange(4) * 0.1, np.zeros(4), np.zeros(4)]
    odometry = np.diff(truth, axis=0)
    images = pa.table({"image": [f"f{f}_c{c}.png" for f in range(4) for c in range(2)],
                       "frame": [f for f in range(4) for _ in range(2)], "camera": [0, 1] * 4})
    for name in images.column("image").to_pylist():
        (folder / "images" / name).write_bytes(b"x")
    (folder / "frames.csv").write_text(frames_csv(truth, odometry))
    (folder / "images.csv").write_text(images_csv(images))
    (folder / "rig.yaml").write_text(rig_yaml(0.3, [0.0, 180.0]))
    return folder


def edit(path: Path, line: int, text: str) -> None:
    lines = path.read_text().splitlines()
    lines[line - 1] = text
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("file,line,text,needle", [
    ("rig.yaml", 3, "height_m: .nan", "rig.yaml: key 'height_m' must be finite, got nan"),
    ("rig.yaml", 3, "height_m: -0.3", "rig.yaml: key 'height_m' = -0.3 is out of range (0..100)"),
    ("rig.yaml", 3, "height_m: '0.3'", "rig.yaml: key 'height_m' must be a number, got '0.3'"),
    ("rig.yaml", 5, "- '0.0'", "rig.yaml: key 'offsets_deg' item 0 must be a number, got '0.0'"),
    ("rig.yaml", 5, "- .inf", "rig.yaml: key 'offsets_deg' item 0 must be finite, got inf"),
    ("frames.csv", 3, "1,1e300,0.0,0.0,0.1,0.0,0.0", "frames.csv: line 3: column 'x' = 1e+300 is out of range"),
    ("frames.csv", 3, "1,0.1,0.0,0.0,1e300,0.0,0.0", "frames.csv: line 3: column 'odo_dx' = 1e+300"),
    ("frames.csv", 3, "1,0.1,0.0,0.0,inf,0.0,0.0", "frames.csv: line 3: column 'odo_dx' is not finite"),
    ("images.csv", 3, "f0_c0.png,0,1", "images.csv: line 3: image 'f0_c0.png' is listed twice (first on line 2)"),
    ("images.csv", 3, "f0_c1.png,0,0", "images.csv: line 3: (frame, camera) (0, 0) is listed twice"),
    ("images.csv", 3, "../frames.csv,0,1", "images.csv: line 3: column 'image': '../frames.csv' is not a plain"),
])
def test_bad_recording_names_file_line_and_value(recording, file, line, text, needle):
    edit(recording / file, line, text)
    with pytest.raises(InputError) as exc:
        read_recording(recording)
    assert needle in str(exc.value) and str(exc.value).startswith(str(recording / file))


def test_a_frame_without_images_names_the_user_files(recording):
    read_recording(recording)
    lines = (recording / "images.csv").read_text().splitlines()
    (recording / "images.csv").write_text("\n".join(lines[:5] + lines[7:]) + "\n")  # frame 2 gone
    for name in ("f2_c0.png", "f2_c1.png"):
        (recording / "images" / name).unlink()
    with pytest.raises(InputError, match=r"frames.csv: line 4: frame 2 has no image in .*images.csv"):
        read_recording(recording)


def test_an_image_that_images_csv_does_not_list_is_named(recording):
    lines = (recording / "images.csv").read_text().splitlines()
    (recording / "images.csv").write_text("\n".join(lines[:-1]) + "\n")  # f3_c1.png unlisted
    with pytest.raises(InputError, match=r"walk/images/f3_c1.png: is not listed in .*walk/images.csv"):
        read_recording(recording)


def test_a_rig_yaml_with_another_key_is_refused(recording):
    (recording / "rig.yaml").write_text("height_m: 0.3\noffsets_deg: [0, 180]\nheight: 3\n")
    with pytest.raises(InputError, match="rig.yaml: unknown key"):
        read_recording(recording)


@pytest.mark.slow
def test_a_trajectory_folder_the_rules_cannot_name_is_refused_with_a_message(tmp_path):
    """walk_a: its tables would be named mcl-..._walk_a, which the trajectory wildcard cannot match."""
    from conftest import copy_workflow

    root = copy_workflow(tmp_path / "repo")
    walk = root / "data" / "mine" / "trajectories" / "walk_a"
    walk.mkdir(parents=True)
    (walk / "frames.csv").write_text("frame,x,y,yaw_deg,odo_dx,odo_dy,odo_dyaw_deg\n0,,,,,,\n")
    run = snakemake(root, "-n", "--config", "dataset=mine")
    out = run.stdout + run.stderr
    assert run.returncode != 0 and "MissingInputException" not in out
    assert "data/mine/trajectories/walk_a: a trajectory folder's name may hold only letters, digits " \
           "and '-'" in out and "rename it, e.g. to walk-a" in out


# --- importers on copies of the real captures -------------------------------------------------------
def _replace_line(path: Path, n: int, text: str) -> None:
    lines = path.read_text().splitlines()
    lines[n - 1] = text
    path.write_text("\n".join(lines) + "\n")


def _camera_file(src: Path) -> Path:
    return min((src / "gt_cameras").iterdir())


IMPORT_CASES = {  # name: (capture, damage(src), file the message names, needle)
    "camera-count": ("castle-P19", lambda s: _replace_line(_camera_file(s), 9, "1024"),
                     lambda s: _camera_file(s), "line 9: size needs 2 numbers, has 1"),
    "camera-lines": ("castle-P19", lambda s: _replace_line(_camera_file(s), 9, ""),
                     lambda s: _camera_file(s), "has 8 lines of numbers, a file of its kind 9"),
    "reflection": ("castle-P19", lambda s: _replace_line(_camera_file(s), 5, "-0.14139 -0.153155 -0.978035"),
                   lambda s: _camera_file(s), "lines 5-7 (R): a reflection (determinant -1)"),
    "shear": ("castle-P19", lambda s: _replace_line(_camera_file(s), 5, "0.5 0.153155 0.978035"),
              lambda s: _camera_file(s), "lines 5-7 (R): not a rotation matrix"),
    "no-images": ("castle-P19", lambda s: shutil.rmtree(s / "images"), lambda s: s / "images",
                  "images folder not found"),
    "non-image": ("castle-P19", lambda s: (s / "images" / "0003.jpg").write_text("not a photograph\n"),
                  lambda s: s / "images" / "0003.jpg", "is not a PNG or JPEG image"),
    "latin1": ("castle-P19", lambda s: _camera_file(s).write_bytes(_camera_file(s).read_bytes() + b"\xe9\n"),
               lambda s: _camera_file(s), "line 10: byte 0xe9 is not UTF-8"),
    "word": ("kitti-seq1", lambda s: _replace_line(s / "poses.txt", 3, "abc " + "0 " * 11),
             lambda s: s / "poses.txt", "line 3: [R | t] number 1 must be a number, got 'abc'"),
    "zero-rotation": ("kitti-seq1", lambda s: _replace_line(s / "poses.txt", 2, "0 " * 12),
                      lambda s: s / "poses.txt", "line 2: R (numbers 1-3, 5-7, 9-11): not a rotation"),
    "kitti-reflection": ("kitti-seq1", lambda s: _replace_line(s / "poses.txt", 2, "-1 0 0 0 0 1 0 0 0 0 1 0"),
                         lambda s: s / "poses.txt", "line 2: R (numbers 1-3, 5-7, 9-11): a reflection"),
    "kitti-shear": ("kitti-seq1", lambda s: _replace_line(s / "poses.txt", 2, "1 0.5 0 0 0 1 0 0 0 0 1 0"),
                    lambda s: s / "poses.txt", "line 2: R (numbers 1-3, 5-7, 9-11): not a rotation"),
    "huge": ("kitti-seq1", lambda s: _replace_line(s / "poses.txt", 2, "1 0 0 1e300 0 1 0 0 0 0 1 0"),
             lambda s: s / "poses.txt", "line 2: [R | t] number 4 = 1e+300 is out of range"),
    "kitti-no-images": ("kitti-seq1", lambda s: shutil.rmtree(s / "images"), lambda s: s / "images",
                        "images folder not found"),
    "kitti-non-image": ("kitti-seq1", lambda s: (s / "images" / "000000.jpg").write_bytes(b"x"),
                        lambda s: s / "images" / "000000.jpg", "is not a PNG or JPEG image"),
    "calib": ("kitti-seq1", lambda s: (s / "calib.txt").write_text("P0: 1 2 3\n"), lambda s: s / "calib.txt",
              "line 1: P0 (the line 'P0: ...' or the first line) must hold the 12 numbers"),
}


@pytest.mark.parametrize("name", list(IMPORT_CASES))
def test_import_of_a_malformed_capture_ends_in_one_message(tmp_path, capsys, name):
    capture, damage, named, needle = IMPORT_CASES[name]
    if not (REAL / capture).is_dir():
        pytest.skip(f"real capture {REAL / capture} not found")
    src = Path(shutil.copytree(REAL / capture, tmp_path / "src"))
    damage(src)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert import_main(["strecha" if capture == "castle-P19" else "kitti", str(src), str(tmp_path / "ds")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"error: {named(src)}: ") and needle in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no dataset, no hidden import folder


# --- digests bound to the artifact's path and its job's config -----------------------------------
TABLE = pa.table({"x": [1.0, 2.0]})


def test_dataset_key_is_the_path_inside_the_dataset(tmp_path, monkeypatch):
    assert dataset_key(tmp_path / "data" / "d" / "poses" / "ours.parquet") == "poses/ours.parquet"
    assert dataset_key(tmp_path / "reports" / "d" / "figures" / "a.png") == "reports/figures/a.png"
    assert dataset_key(tmp_path / "elsewhere.parquet") is None
    (tmp_path / "Snakefile").write_text("")
    monkeypatch.chdir(tmp_path)
    assert dataset_key("data/d/data/x/y.parquet") == "data/x/y.parquet"  # from the project root


def test_swapped_artifacts_are_refused_naming_the_path_they_were_made_for(tmp_path):
    d = tmp_path / "data" / "d" / "poses"
    for name in ("colmap_incremental", "colmap_global"):
        write_parquet(TABLE, d / f"{name}.parquet", stage="s", params={}, inputs={})
    os.rename(d / "colmap_incremental.parquet", d / "tmp")
    os.rename(d / "colmap_global.parquet", d / "colmap_incremental.parquet")
    os.rename(d / "tmp", d / "colmap_global.parquet")
    with pytest.raises(InputError, match=r"colmap_global.parquet: was made for path "
                                         r"'poses/colmap_incremental.parquet', not for this one"):
        read_parquet(d / "colmap_global.parquet")
    for name in ("a.json", "b.json"):  # with their sidecars
        write_text(d / name, json.dumps({"n": name}) + "\n")
        record_digest(d / name, "s")
    for suffix in ("", ".provenance.json"):
        os.rename(d / f"a.json{suffix}", d / "tmp")
        os.rename(d / f"b.json{suffix}", d / f"a.json{suffix}")
        os.rename(d / "tmp", d / f"b.json{suffix}")
    with pytest.raises(InputError, match=r"a.json: was made for path 'poses/b.json'"):
        verify_file(d / "a.json")


def test_config_record_takes_the_params_that_are_config_values():
    config = {"filter": {"min_poses": 16, "block": 3}, "classes": {"eps": 2}, "regions": {"eps": [0, 1]},
              "poses": {"seed": 0}, "localize": {"seed": 0, "points": {"x": 1}}}
    params = [("filter", {"min_poses": 16, "block": 3}), ("eps", 2), ("seed", 0), ("folder", "data/d"),
              ("points", {"x": 1})]
    assert config_record(params, config) == {"filter": {"min_poses": 16, "block": 3}, "classes.eps": 2,
                                             "localize.points": {"x": 1}}  # seed: two entries hold 0
    assert config_mismatch({"filter": {"min_poses": 16}}, config) is None
    assert config_mismatch({"filter": {"min_poses": 16}}, {"filter": {"min_poses": 4}}) == \
        "made with filter.min_poses 16, config says 4"
    assert config_mismatch({"classes.eps": 2}, {}) == "made with classes.eps 2, config says None"


def test_a_replayed_output_of_another_parameter_value_is_refused_by_the_next_stage(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data" / "d").mkdir(parents=True)
    made_with = {"filter": {"min_poses": 16, "block": 3}}
    with job_config(config_record(made_with.items(), made_with)):
        write_parquet(TABLE, "data/d/visibility_filtered.parquet", stage="filter", params={}, inputs={})
    ran = []
    job = SimpleNamespace(input=["data/d/visibility_filtered.parquet"], output=["data/d/regions/x.parquet"],
                          log=[], rule="regions", params=SimpleNamespace(items=lambda: []),
                          config={"filter": {"min_poses": 4, "block": 3}})
    with pytest.raises(SystemExit) as exc:
        stage.run(job, ran.append)
    assert exc.value.code == 1 and not ran and not (tmp_path / "data" / "d" / "regions").exists()
    job.config["filter"]["min_poses"] = 16  # the config it was made with: taken
    stage.run(job, ran.append)
    assert ran == [job]


# --- a safe audit, on a synthetic project ---------------------------------------------------------
@pytest.fixture
def project(tmp_path, monkeypatch) -> Path:
    """A project with a dataset ``d``: an input table, a filter output made from it with
    filter.min_poses 4, and a JSON artifact made from that (Snakemake's summary left out)."""
    root = tmp_path / "repo"
    (root / "data" / "d").mkdir(parents=True)
    (root / "Snakefile").write_text("")
    (root / "config.yaml").write_text(yaml.safe_dump({"filter": {"min_poses": 4, "block": 3}}))
    monkeypatch.setattr(audit_mod, "snakemake_summary", lambda root, name, overlays: {})
    monkeypatch.chdir(root)
    write_text("data/d/poses.csv", "image,pose,x,y,yaw_deg\na.png,0,0,0,0\n")
    made_with = {"filter": {"min_poses": 4, "block": 3}}
    with job_config(config_record(made_with.items(), made_with)):
        write_parquet(TABLE, "data/d/visibility_filtered.parquet", stage="filter", params={},
                      record=provenance("filter", {}, {"poses": "data/d/poses.csv"}))
        write_text("data/d/metrics/filtering.json", "{}\n")
        record_digest("data/d/metrics/filtering.json", "filter", inputs=["data/d/visibility_filtered.parquet"])
    return root


def statuses(root: Path, dataset: str = "d", overlays=()) -> dict[str, tuple[str, str]]:
    return {p: (e.status, "; ".join(e.reasons)) for p, e in
            audit_mod.audit(root / "data" / dataset, list(overlays)).items()}


def test_audit_flags_swapped_replayed_and_accepts_a_copied_dataset(project):
    assert {s for s, _ in statuses(project).values()} == {"ok"}
    shutil.copytree(project / "data" / "d", project / "data" / "copy")
    (project / "data" / "d" / "poses.csv").write_text("image,pose,x,y,yaw_deg\nb.png,0,0,0,0\n")
    copied = statuses(project, "copy")  # its records name its own files, not the original's
    assert {s for s, _ in copied.values()} == {"ok"}, copied
    assert statuses(project)["data/d/visibility_filtered.parquet"][0] == "stale"

    (project / "config.yaml").write_text(yaml.safe_dump({"filter": {"min_poses": 16, "block": 3}}))
    replayed = statuses(project, "copy")
    assert replayed["data/copy/visibility_filtered.parquet"] == ("stale", "made with filter.min_poses 4, "
                                                                          "config says 16")
    assert replayed["data/copy/metrics/filtering.json"][0] == "stale"


def test_audit_flags_two_swapped_artifacts(project):
    d = project / "data" / "d"
    write_parquet(TABLE, d / "filter_stats.parquet", stage="filter", params={}, inputs={})
    os.rename(d / "filter_stats.parquet", d / "tmp")
    os.rename(d / "visibility_filtered.parquet", d / "filter_stats.parquet")
    os.rename(d / "tmp", d / "visibility_filtered.parquet")
    seen = statuses(project)
    assert seen["data/d/filter_stats.parquet"] == (
        "modified", "was made for path 'visibility_filtered.parquet', not for this one (swapped with another "
                    "artifact, or copied from elsewhere)")
    assert seen["data/d/visibility_filtered.parquet"][0] == "modified"
    assert seen["data/d/metrics/filtering.json"] == ("stale", "made from data/d/visibility_filtered.parquet, "
                                                              "which is modified")


def test_audit_honours_every_overlay_in_order(project):
    (project / "a.yaml").write_text(yaml.safe_dump({"filter": {"min_poses": 16}, "x": 1}))
    (project / "b.yaml").write_text(yaml.safe_dump({"filter": {"min_poses": 4}}))
    config = audit_mod.load_config(project, "d", ["a.yaml", "b.yaml"])
    assert config == {"filter": {"min_poses": 4, "block": 3}, "x": 1, "dataset": "d"}  # deep merge
    assert {s for s, _ in statuses(project, overlays=["a.yaml", "b.yaml"]).values()} == {"ok"}
    assert statuses(project, overlays=["b.yaml", "a.yaml"])["data/d/visibility_filtered.parquet"][0] == "stale"
    assert audit_mod.main(["data/d", "--configfile", "a.yaml", "b.yaml"]) == 0  # as snakemake takes them
    assert audit_mod.main(["data/d", "--configfile", "b.yaml", "--configfile", "a.yaml"]) == 1
    command = audit_mod.summary_command("d", ["a.yaml", "b.yaml"])
    assert command[command.index("--configfile"):] == ["--configfile", "a.yaml", "b.yaml"]  # one flag


def crafted(project: Path, recorded: str) -> None:
    """An artifact whose provenance records ``recorded`` as an input (a device, a link out)."""
    record = provenance("crafted", {}, {})
    record["inputs"] = {"x": {"path": recorded, "sha256": "0" * 64}}
    write_parquet(TABLE, project / "data" / "d" / "crafted.parquet", stage="crafted", params={}, record=record)


@pytest.mark.parametrize("kind", ["device", "fifo", "link-out", "climb"])
def test_audit_never_reads_outside_the_dataset_nor_waits_on_a_device(project, tmp_path, kind):
    d = project / "data" / "d"
    if kind == "device":
        crafted(project, "/dev/zero")
    elif kind == "fifo":
        os.mkfifo(d / "pipe")
        crafted(project, "pipe")
    elif kind == "link-out":
        (tmp_path / "secret.txt").write_text("not the dataset's\n")
        (d / "secret").symlink_to(tmp_path / "secret.txt")
        crafted(project, "secret")
    else:
        crafted(project, "../../../secret.txt")
    start = time.perf_counter()
    status, reason = statuses(project)["data/d/crafted.parquet"]
    assert time.perf_counter() - start < 5
    assert status in ("modified", "stale") and "not read" in reason, reason


def test_audit_of_a_fifo_in_place_of_an_artifact_does_not_wait(project):
    os.mkfifo(project / "data" / "d" / "x.parquet")
    os.mkfifo(project / "data" / "d" / "y.json")
    (project / "data" / "d" / "y.json.provenance.json").write_text(json.dumps(
        {"artifact": "y.json", "stage": "s", "content_sha256": "0" * 64}))
    seen = statuses(project)
    assert seen["data/d/x.parquet"] == ("modified", "is not a regular file (a device, FIFO or socket): not read")
    assert seen["data/d/y.json"][0] == "modified" and "not read" in seen["data/d/y.json"][1]


def test_audit_command_exits_2_with_one_message_on_a_folder_that_is_not_a_dataset(tmp_path):
    run = subprocess.run([sys.executable, "-m", "landmarkdb.audit", str(tmp_path)], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.startswith("error: ") and "not a dataset folder" in run.stderr


# --- end to end, on a copy of the room-tiny run ------------------------------------------------------
def audit_lines(root: Path, dataset: str = "room-tiny", *overlays: str) -> tuple[int, dict[str, str], str]:
    run = subprocess.run([sys.executable, "-m", "landmarkdb.audit", f"data/{dataset}", *(
        ["--configfile", *overlays] if overlays else [])], cwd=root, capture_output=True, text=True, timeout=900)
    lines = {line.split()[1]: line for line in run.stdout.splitlines()[:-1]}
    return run.returncode, lines, run.stdout + run.stderr


def swap(a: Path, b: Path) -> None:
    tmp = a.with_name(a.name + ".swap")
    os.rename(a, tmp)
    os.rename(b, a)
    os.rename(tmp, b)


def test_overlays_a_copied_dataset_and_swapped_tables_of_a_run(tiny_run, tmp_path):
    root = Path(shutil.copytree(tiny_run, tmp_path / "repo", symlinks=True))
    d = root / "data" / "room-tiny"
    (root / "one.yaml").write_text(yaml.safe_dump({"filter": {"min_poses": 2}}))
    (root / "two.yaml").write_text(yaml.safe_dump({"poses": {"seed": 0}}))
    code, _, out = audit_lines(root, "room-tiny", "one.yaml", "two.yaml")  # the last overlay does not hide the first
    assert code == 1 and "filter.min_poses" in out and "missing" not in out.splitlines()[-1], out[-2000:]

    # a copied dataset audits its own files, not the original's
    shutil.copytree(d, root / "data" / "copy", symlinks=True)
    shutil.copytree(root / "reports" / "room-tiny", root / "reports" / "copy", symlinks=True)
    camera, st = (d / "camera.yaml").read_text(), (d / "camera.yaml").stat()
    (d / "camera.yaml").write_text(camera + "# edited\n")
    code, _, out = audit_lines(root, "copy")
    assert code == 0 and out.splitlines()[-1].endswith("all ok"), out[-3000:]
    (d / "camera.yaml").write_text(camera)
    os.utime(d / "camera.yaml", ns=(st.st_atime_ns, st.st_mtime_ns))

    # two swapped mapper tables, each keeping its mtime (so Snakemake makes neither again)
    swap(d / "poses" / "colmap_incremental.parquet", d / "poses" / "colmap_global.parquet")
    code, lines, out = audit_lines(root)
    assert code == 1
    assert "modified" in lines["data/room-tiny/poses/colmap_global.parquet"]
    assert "was made for path 'poses/colmap_incremental.parquet'" in lines["data/room-tiny/poses/colmap_global.parquet"]
    run = snakemake(root, "--cores", "2", "--forcerun", "data/room-tiny/poses.parquet", "--until",
                    "data/room-tiny/poses.parquet", "--config", "dataset=room-tiny")
    assert run.returncode != 0 and "Traceback" not in run.stderr
    assert "was made for path 'poses/colmap_" in run.stderr and not (d / "poses.parquet").exists()
