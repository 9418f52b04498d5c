"""Hardening: file system errors at a stage's edge, artifact digests, permissions,
the COLMAP importer against cut models and image names that lead out, the dataset name, the
grid position check and the audit command.

The dataset cases of the same issue (encodings, bounded YAML, contradictions, links, a tampered
intermediate read by the next stage) run with the other bad-input cases in ``test_bad_input``
(one Snakemake run for all of them).
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pycolmap
import pytest
import yaml

from conftest import copy_workflow, snakemake
from landmarkdb import colmap_io
from landmarkdb.artifacts import read_parquet, read_provenance, sidecar, verify, write_parquet
from landmarkdb.colmap_files import check_model_files
from landmarkdb.dataset import POSES_CSV_SCHEMA, check_grid_positions
from landmarkdb.errors import InputError
from test_colmap_io import SPACING, pinhole, synthetic_model

TABLE = pa.table({"pose": pa.array([3, 1, None], pa.int32()), "name": ["a", "b", "c"]})


# --- digests ------------------------------------------------------------------------------------
def test_digest_keeps_files_byte_identical_and_finds_any_change(tmp_path):
    a, b = tmp_path / "a.parquet", tmp_path / "b" / "a.parquet"
    for p in (a, b):
        write_parquet(TABLE, p, stage="s", params={"k": 1}, inputs={})
    assert a.read_bytes() == b.read_bytes()  # same content, same bytes, digest included
    assert read_provenance(a)["content_sha256"] and read_parquet(a).equals(TABLE)

    meta = pq.read_schema(a).metadata
    pq.write_table(TABLE.slice(0, 2).replace_schema_metadata(meta), tmp_path / "rows.parquet")
    edited = {**meta, b"landmarkdb": meta[b"landmarkdb"].replace(b'"k": 1', b'"k": 2')}
    pq.write_table(TABLE.replace_schema_metadata(edited), tmp_path / "params.parquet")
    for name in ("rows", "params"):
        with pytest.raises(InputError, match=rf"{name}.parquet: was modified after it was written .*"
                                             rf"--forcerun .*{name}.parquet"):
            read_parquet(tmp_path / f"{name}.parquet")
    pq.write_table(TABLE, tmp_path / "foreign.parquet")  # no provenance: made elsewhere, taken as is
    assert verify(tmp_path / "foreign.parquet") is None
    assert read_parquet(tmp_path / "foreign.parquet").num_rows == 3


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_artifacts_get_the_permissions_of_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        write_parquet(TABLE, tmp_path / "t.parquet", stage="s", params={}, inputs={})
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "t.parquet").stat().st_mode) == 0o666 & ~umask


# --- file system errors at a stage's edge ------------------------------------------------------
STAGE = """
import sys
from types import SimpleNamespace
import numpy as np, pyarrow as pa
from landmarkdb import stage
from landmarkdb.artifacts import checksum, write_parquet

def main(sm):
    for p in sm.input:
        checksum(p)
    table = pa.table({"x": np.random.default_rng(0).random(400_000)})
    write_parquet(table, sm.output[0], stage="test", params={}, inputs={})

stage.run(SimpleNamespace(input=sys.argv[2:], output=[sys.argv[1]], log=[]), main)
"""


def run_stage(root: Path, output: str, *inputs: str, fsize: int | None = None):
    script = root / "stage_script.py"
    script.write_text(STAGE)
    limit = None if fsize is None else (lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize)))
    return subprocess.run([sys.executable, str(script), output, *inputs], cwd=root, capture_output=True,
                          text=True, preexec_fn=limit, timeout=120)


def assert_one_message(run, *needles):
    assert run.returncode == 1, run.stderr
    assert "Traceback" not in run.stderr, run.stderr
    errors = [line for line in run.stderr.splitlines() if " ERROR " in line]
    assert len(errors) == 1, run.stderr
    for needle in needles:
        assert needle in errors[0], errors[0]


def no_output(folder: Path) -> list[str]:
    return [p.name for p in folder.rglob("*") if p.is_file()] if folder.exists() else []


def test_full_disk_dangling_link_and_bad_folder_end_in_one_message(tmp_path):
    (tmp_path / "data" / "d").mkdir(parents=True)
    # the file size limit (ulimit -f) stands for a full disk: writes fail with EFBIG
    full = run_stage(tmp_path, "data/d/out.parquet", fsize=200_000)
    assert_one_message(full, "data/d/out.parquet: cannot be written: File too large")
    assert no_output(tmp_path / "data" / "d") == []  # no partial file, no temporary file
    (tmp_path / "data" / "d" / "in.csv").symlink_to(tmp_path / "gone.csv")
    dangling = run_stage(tmp_path, "data/d/out.parquet", "data/d/in.csv")
    assert_one_message(dangling, "data/d/in.csv: No such file or directory")
    (tmp_path / "data" / "file").write_text("a file where a folder should be\n")
    blocked = run_stage(tmp_path, "data/file/out.parquet")
    assert_one_message(blocked, "data/file/out.parquet: cannot be written: data/file is not a folder")
    if os.geteuid() != 0:  # root writes into read-only folders
        (tmp_path / "data" / "ro").mkdir()
        (tmp_path / "data" / "ro").chmod(0o555)
        ro = run_stage(tmp_path, "data/ro/out.parquet")
        assert_one_message(ro, "data/ro/out.parquet: cannot be written: Permission denied")
    outside = run_stage(tmp_path, "elsewhere/out.parquet")
    assert_one_message(outside, "elsewhere/out.parquet: output path resolves to", "outside data/ or reports/")
    sneaky = run_stage(tmp_path, "data/d/out.parquet", "data/../secret.txt")
    assert_one_message(sneaky, "data/../secret.txt: input path lies outside data/ or reports/")
    assert not (tmp_path / "elsewhere").exists()


# --- COLMAP import ------------------------------------------------------------------------------
def import_cli(capsys, model: Path, images: Path, out: Path) -> tuple[int, str]:
    """The import command line, in process: (exit status, stderr)."""
    code = colmap_io.main(["import", str(model), str(images), str(out), "--spacing", str(SPACING),
                           "--scale", str(1 / 3)])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("text", [False, True])
def test_cut_colmap_models_are_refused_within_seconds(tmp_path, capsys, text):
    ext = ".txt" if text else ".bin"
    model, images, _ = synthetic_model(tmp_path, text=text)
    for part in ("cameras", "images", "frames"):
        f = model / f"{part}{ext}"
        data = f.read_bytes()
        f.write_bytes(data[:-10])
        start = time.monotonic()
        code, err = import_cli(capsys, model, images, tmp_path / "out")
        assert time.monotonic() - start < 5
        assert code == 1 and err.startswith(f"error: {f}:") and err.count("\n") == 1, err
        assert "cut short" in err, err
        assert not (tmp_path / "out").exists()
        f.write_bytes(data)
    assert import_cli(capsys, model, images, tmp_path / "out")[0] == 0  # the uncut model imports


@pytest.mark.parametrize("text", [False, True])
def test_colmap_model_checks_accept_a_two_camera_rig(tmp_path, text):
    """The rig layout (a second sensor with its pose) as pycolmap writes it passes the checks."""
    rec = pycolmap.Reconstruction()
    cams = [pinhole(params=(300.0, 300.0, 160.0, 120.0)) for _ in range(2)]
    cams[1].camera_id = 2
    for cam in cams:
        rec.add_camera(cam)
    rig = pycolmap.Rig(rig_id=1)
    rig.add_ref_sensor(cams[0].sensor_id)
    rig.add_sensor(cams[1].sensor_id, pycolmap.Rigid3d(pycolmap.Rotation3d(), np.array([0.1, 0.0, 0.0])))
    rec.add_rig(rig)
    frame = pycolmap.Frame(frame_id=1, rig_id=1)
    for cam in cams:
        frame.add_data_id(pycolmap.data_t(cam.sensor_id, cam.camera_id))
    frame.rig_from_world = pycolmap.Rigid3d()
    rec.add_frame(frame)
    for cam in cams:
        rec.add_image(pycolmap.Image(name=f"{cam.camera_id}.png", camera_id=cam.camera_id,
                                     image_id=cam.camera_id, frame_id=1))
    (rec.write_text if text else rec.write)(tmp_path)
    check_model_files(tmp_path)
    assert pycolmap.Reconstruction(tmp_path).num_images() == 2


def test_colmap_camera_without_focal_length_is_refused(tmp_path, capsys):
    model, images, _ = synthetic_model(tmp_path, camera=pinhole(params=(0.0, 0.0, 160.5, 120.5)))
    code, err = import_cli(capsys, model, images, tmp_path / "out")
    assert code == 1 and "camera 1: focal length 0, 0 px and size 320x240 must be positive" in err, err
    assert not (tmp_path / "out").exists()


def renamed_model(tmp_path: Path, name: str) -> tuple[Path, Path]:
    """The synthetic model with its first image renamed to ``name`` (text model)."""
    model, images, _ = synthetic_model(tmp_path, text=True)
    f = model / "images.txt"
    f.write_text(f.read_text().replace("cam/p0_h000.png", name, 1))
    return model, images


@pytest.mark.parametrize("name", ["ABS", "cam/../../secret.png", "cam/link.png"])
def test_colmap_image_names_stay_inside_the_image_folder(tmp_path, capsys, name):
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"not for the dataset")
    name = str(secret) if name == "ABS" else name
    model, images = renamed_model(tmp_path / "m", name)
    if name == "cam/link.png":
        (images / "cam" / "link.png").symlink_to(secret)
    out = tmp_path / "m" / "out"
    code, err = import_cli(capsys, model, images, out)
    assert code == 1 and err.count("\n") == 1, err
    if name == "cam/link.png":
        assert "cam/link.png: image 'cam/link.png' is a link that leads out of" in err, err
    else:
        assert f"image name {name!r} must be a relative path inside the image folder" in err, err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m", "secret.png"]


# --- grid positions ----------------------------------------------------------------------------
def poses(cells, xy) -> pa.Table:
    n = len(cells)
    return pa.table({"image": [f"{k}.png" for k in range(n)], "pose": list(range(n)),
                     "grid_i": [c[0] for c in cells], "grid_j": [c[1] for c in cells],
                     "x": [p[0] for p in xy], "y": [p[1] for p in xy], "yaw_deg": [0.0] * n},
                    schema=POSES_CSV_SCHEMA)


def test_grid_position_check_fits_any_grid_and_names_the_pose_off_its_cell():
    cells = [(i, j) for j in range(3) for i in range(4)]
    turn = np.deg2rad(30)
    R = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    jitter = np.random.default_rng(0).normal(0, 0.02, (len(cells), 2))
    xy = np.array(cells) * 0.4 @ R.T + [7.0, -3.0] + jitter  # turned, shifted, 2 cm jitter
    check_grid_positions(poses(cells, xy), 0.5, "poses.csv")
    xy[5] += [0.3, 0.0]  # 0.3 m off: more than half of the 0.4 m spacing
    with pytest.raises(InputError, match=r"poses.csv: line 7: pose 5 at .* is 0\.[23]\d* m from the "
                                         r"nominal position .* of its grid cell \(1, 1\), more than "
                                         r"pose_graph.max_grid_offset = 0.5 x the 0.4\d* m grid spacing"):
        check_grid_positions(poses(cells, xy), 0.5, "poses.csv")
    check_grid_positions(poses(cells, xy), 1.0, "poses.csv")  # a looser bound lets it pass


# --- dataset name ------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", ["..", ".", "../x", "/tmp"])
def test_dataset_name_is_one_plain_folder_name(tmp_path, name):
    repo = copy_workflow(tmp_path / "repo")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    run = snakemake(repo, "-n", "--cores", "1", "--config", f"dataset={name}")
    out = run.stdout + run.stderr
    assert run.returncode != 0
    assert "invalid configuration" in out and f"dataset: '{name}' does not match" in out, out[-2000:]
    assert "Traceback" not in out
    after = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if ".snakemake" not in p.parts)
    assert after == before


# --- the audit command -------------------------------------------------------------------------
def audit(root: Path) -> tuple[int, dict[str, str], str]:
    run = subprocess.run([sys.executable, "-m", "landmarkdb.audit", "data/room-tiny"], cwd=root,
                         capture_output=True, text=True, timeout=600)
    lines = run.stdout.splitlines()
    status = {line.split()[1]: line.split()[0] for line in lines[:-1]}
    return run.returncode, status, run.stdout + run.stderr


@pytest.fixture(scope="module")
def audited(tiny_run, tmp_path_factory):
    """A copy of the session's room-tiny run, audited fresh, after a parameter change in
    config.yaml, and after half the rows of classes.parquet were deleted (metadata kept)."""
    root = Path(shutil.copytree(tiny_run, tmp_path_factory.mktemp("audit") / "repo", symlinks=True))
    seen = {"fresh": audit(root)}
    cfg_path = root / "config.yaml"
    original = cfg_path.read_text()
    cfg = yaml.safe_load(original)
    cfg["filter"]["min_poses"] += 1
    cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    seen["param"] = audit(root)
    cfg_path.write_text(original)
    classes = root / "data" / "room-tiny" / "classes.parquet"
    table = pq.read_table(classes)
    pq.write_table(table.slice(0, table.num_rows // 2), classes)  # schema metadata kept
    seen["tampered"] = audit(root)
    seen["rerun"] = snakemake(root, "--cores", "2", "--config", "dataset=room-tiny")
    return root, seen


@pytest.mark.slow
def test_audit_of_a_fresh_run_is_all_ok(audited):
    _, seen = audited
    code, status, out = seen["fresh"]
    assert code == 0, out
    assert set(status.values()) == {"ok"}, out
    for name in ("features.parquet", "classes.parquet", "poses.parquet", "visibility_filtered.parquet",
                 "metrics/classes.json"):
        assert f"data/room-tiny/{name}" in status, out
    assert "reports/room-tiny/index.html" in status and out.rstrip().endswith("all ok")
    for name in ("images", "colmap/0/incremental", "colmap/databases", "poses/ours.json"):
        assert f"data/room-tiny/{name}" in status, out  # folders and files with a digest sidecar
    assert not any(p.endswith(".provenance.json") for p in status), out


@pytest.mark.slow
def test_audit_finds_a_changed_parameter(audited):
    _, seen = audited
    code, status, out = seen["param"]
    assert code == 1
    stale = {p for p, s in status.items() if s == "stale"}
    assert {"data/room-tiny/visibility_filtered.parquet", "data/room-tiny/filter_stats.parquet"} <= stale, out
    assert any(p.startswith("data/room-tiny/regions/") for p in stale), out  # made from a stale input
    assert status["data/room-tiny/features.parquet"] == status["data/room-tiny/classes.parquet"] == "ok"


@pytest.mark.slow
def test_audit_finds_a_tampered_intermediate_and_what_depends_on_it(audited):
    root, seen = audited
    code, status, out = seen["tampered"]
    assert code == 1
    assert status["data/room-tiny/classes.parquet"] == "modified", out
    stale = {p for p, s in status.items() if s == "stale"}
    assert {"data/room-tiny/pairs.parquet", "data/room-tiny/poses.parquet"} <= stale, out
    assert any(p.startswith("data/room-tiny/landmarks/") for p in stale), out
    # past the COLMAP checkpoint too: a component's model is made from a database inside the
    # stale colmap/databases folder, and its tables from that model
    for made in ("colmap/0/incremental", "poses/colmap_incremental/0.parquet", "poses/colmap_global/0.json"):
        assert f"data/room-tiny/{made}" in stale, out
    assert status["data/room-tiny/features.parquet"] == status["data/room-tiny/visibility.parquet"] == "ok"
    rerun = seen["rerun"]  # the next run stops at the first reader of the tampered file
    out = rerun.stdout + rerun.stderr
    assert rerun.returncode != 0
    assert ("data/room-tiny/classes.parquet: was modified after it was written (its content does not "
            "match the digest in its provenance); make it again with: snakemake --cores 2 --forcerun "
            "data/room-tiny/classes.parquet --config dataset=room-tiny") in out, out[-3000:]
    assert "Traceback" not in out


@pytest.fixture(scope="module")
def audited_files(tiny_run, tmp_path_factory):
    """A copy of the session's room-tiny run with one metrics JSON edited and the digest sidecar of
    the report page deleted: audited, then run again."""
    root = Path(shutil.copytree(tiny_run, tmp_path_factory.mktemp("audit-files") / "repo", symlinks=True))
    data = root / "data" / "room-tiny"
    fragment = data / "metrics" / "filtering.json"
    value = json.loads(fragment.read_text())
    fragment.write_text(json.dumps({**value, "edited": True}, indent=1) + "\n")
    sidecar(root / "reports" / "room-tiny" / "index.html").unlink()
    return audit(root), snakemake(root, "--cores", "2", "--config", "dataset=room-tiny")


@pytest.mark.slow
def test_audit_checks_the_digests_of_json_and_html(audited_files):
    (code, status, out), rerun = audited_files
    assert code == 1
    assert status["data/room-tiny/metrics/filtering.json"] == "modified", out
    assert "filtering.json.provenance.json" in out
    assert status["reports/room-tiny/index.html"] == "modified", out
    assert "no digest recorded (no index.html.provenance.json beside it)" in out
    assert status["reports/room-tiny/metrics.json"] == "stale", out  # made from the edited fragment
    assert status["data/room-tiny/metrics/classes.json"] == status["data/room-tiny/poses.parquet"] == "ok"
    out = rerun.stdout + rerun.stderr  # the next run stops at the first reader of the edited file
    assert rerun.returncode != 0
    assert ("data/room-tiny/metrics/filtering.json: was modified after it was written (its content does not "
            "match the digest in filtering.json.provenance.json); make it again with: snakemake --cores 2 "
            "--forcerun data/room-tiny/metrics/filtering.json --config dataset=room-tiny") in out, out[-3000:]
    assert "Traceback" not in out
