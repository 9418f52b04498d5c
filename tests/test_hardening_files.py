"""Hardening, the artifacts that are not Parquet and the writes that fail: digest
sidecars (JSON, HTML, folders) checked by the next stage, a read-only output folder (in process,
and as an unprivileged user on a copy of room-tiny), an atomic COLMAP export, and the hardened
CSV reader of a tracking recording.
"""

from __future__ import annotations

import errno
import json
import multiprocessing
import os
import pwd
import re
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pyarrow as pa
import pycolmap
import pytest
from landmarkdb import colmap_io, stage
from landmarkdb.artifacts import (
    bound_digest,
    checksum,
    record_digest,
    sidecar,
    umask_mode,
    verify_file,
    write_parquet,
    write_text,
)
from landmarkdb.errors import InputError
from landmarkdb.report.metrics import merge_fragments
from landmarkdb.tracking.recording import read_recording


# --- digest sidecars -----------------------------------------------------------------------------
def test_sidecar_digest_of_a_file_and_a_folder_finds_any_change(tmp_path):
    page = tmp_path / "data" / "d" / "index.html"
    write_text(page, "<p>1</p>\n")
    record_digest(page, "report_html")
    first = sidecar(page).read_bytes()
    record_digest(page, "report_html")
    assert sidecar(page).read_bytes() == first  # nothing in it changes between runs
    assert verify_file(page) == {"artifact": "index.html", "stage": "report_html",  # its dataset path
                                 "content_sha256": bound_digest(checksum(page), {"artifact": "index.html"})}
    model = tmp_path / "data" / "d" / "model"
    (model / "sparse").mkdir(parents=True)
    (model / "sparse" / "images.bin").write_bytes(b"12")
    record_digest(model, "poses_colmap_map")
    (model / ".snakemake_timestamp").touch()  # Snakemake's marker of a finished directory() output
    assert verify_file(model)["stage"] == "poses_colmap_map"

    page.write_text("<p>2</p>\n")
    (model / "sparse" / "images.bin").write_bytes(b"13")
    for path in (page, model):
        with pytest.raises(InputError, match=rf"{path.name}: was modified after it was written \(its content "
                                             rf"does not match the digest in {path.name}.provenance.json\); "
                                             rf"make it again with: snakemake --cores 2 --forcerun "
                                             rf".*data/d/{path.name} --config dataset=d$"):
            verify_file(path)
    page.unlink()
    with pytest.raises(InputError, match=r"index.html: not found \(its digest record"):
        verify_file(page)
    sidecar(model).write_text("{}")
    with pytest.raises(InputError, match=r"model.provenance.json: records no content digest"):
        verify_file(model)
    (tmp_path / "poses.csv").write_text("image\n")
    assert verify_file(tmp_path / "poses.csv") is None  # no sidecar: a user's input, taken as is


JSON_STAGE = """
import json, sys
from types import SimpleNamespace
from landmarkdb import stage
from landmarkdb.artifacts import write_text
from landmarkdb.artifacts import read_json

def main(sm):
    value = {"n": 1} if not sm.input else read_json(sm.input[0])
    write_text(sm.output[0], json.dumps(value) + "\\n")

stage.run(SimpleNamespace(input=sys.argv[2:], output=[sys.argv[1]], log=[], rule="json_stage"), main)
"""


def json_stage(root: Path, output: str, *inputs: str) -> subprocess.CompletedProcess:
    script = root / "json_stage.py"
    script.write_text(JSON_STAGE)
    return subprocess.run([sys.executable, str(script), output, *inputs], check=False, cwd=root,
                          capture_output=True, text=True, timeout=120)


def error_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if " ERROR " in line]


def test_stage_records_the_digest_of_its_outputs_and_checks_its_inputs(tmp_path):
    data = tmp_path / "data" / "d"
    data.mkdir(parents=True)
    assert json_stage(tmp_path, "data/d/a.json").returncode == 0
    assert verify_file(data / "a.json")["stage"] == "json_stage"
    assert json_stage(tmp_path, "data/d/b.json", "data/d/a.json").returncode == 0
    (data / "a.json").write_text(json.dumps({"n": 2}) + "\n")  # edited by hand
    run = json_stage(tmp_path, "data/d/c.json", "data/d/a.json")
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr
    assert len(error_lines(run.stderr)) == 1, run.stderr
    assert ("data/d/a.json: was modified after it was written (its content does not match the digest in "
            "a.json.provenance.json); make it again with: snakemake --cores 2 --forcerun data/d/a.json "
            "--config dataset=d") in run.stderr
    assert not (data / "c.json").exists() and not sidecar(data / "c.json").exists()


def test_a_file_inside_a_folder_artifact_is_checked_through_the_folder(tmp_path):
    """A COLMAP component's database lies in the checkpoint's folder output: a job reading it checks
    the folder's digest, and its own sidecar records the input path the audit follows."""
    folder = tmp_path / "data" / "d" / "dbs"
    folder.mkdir(parents=True)
    (folder / "0.json").write_text(json.dumps({"n": 1}) + "\n")
    record_digest(folder, "checkpoint")
    assert json_stage(tmp_path, "data/d/b.json", "data/d/dbs/0.json").returncode == 0
    assert verify_file(tmp_path / "data" / "d" / "b.json")["inputs"] == ["dbs/0.json"]  # dataset path
    (folder / "0.json").write_text(json.dumps({"n": 2}) + "\n")
    run = json_stage(tmp_path, "data/d/c.json", "data/d/dbs/0.json")
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr
    assert "data/d/dbs: was modified after it was written" in run.stderr, run.stderr
    assert not (tmp_path / "data" / "d" / "c.json").exists()


# --- a read-only output folder --------------------------------------------------------------------
@pytest.mark.parametrize("code", [errno.EACCES, errno.EROFS])
def test_a_refused_write_is_one_message_naming_the_file(tmp_path, monkeypatch, code):
    """The atomic writer's first step (its temporary file) fails as in a read-only folder or on a
    read-only file system: an InputError naming the artifact, and nothing is left behind."""
    def refuse(*args, **kwargs):
        raise (PermissionError if code == errno.EACCES else OSError)(code, os.strerror(code))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    out = tmp_path / "data" / "d"
    for path, write in ((out / "m.json", lambda p: write_text(p, "{}\n")),
                        (out / "t.parquet", lambda p: write_parquet(pa.table({"x": [1]}), p, stage="s",
                                                                     params={}, inputs={}))):
        with pytest.raises(InputError) as info:
            write(path)
        assert str(info.value) == f"{path}: cannot be written: {os.strerror(code)}"
    assert list(out.iterdir()) == []


def _drop_to_nobody() -> None:
    user = pwd.getpwnam("nobody")
    os.setgroups([])
    os.setgid(user.pw_gid)
    os.setuid(user.pw_uid)


def _as_nobody(target, timeout: float = 120) -> int:
    """Run ``target()`` in a forked child that first drops to user nobody; its exit status.

    A fork without exec: this interpreter may live where nobody cannot enter (here under /root),
    and what is tested is the stage's edge, not the interpreter's start.
    """
    def child() -> None:
        if os.geteuid() == 0:
            _drop_to_nobody()
        target()

    proc = multiprocessing.get_context("fork").Process(target=child)
    proc.start()
    proc.join(timeout)
    if proc.is_alive():
        proc.kill()
        pytest.fail(f"the unprivileged child did not end within {timeout} s")
    return proc.exitcode


def _can_drop_privileges() -> None:
    """Skip, saying why, where this process cannot become user nobody."""
    if os.geteuid() != 0:
        return  # not root: chmod 555 stops our own writes already
    try:
        pwd.getpwnam("nobody")
    except KeyError:
        pytest.skip("no user nobody to drop privileges to")
    if _as_nobody(lambda: os.geteuid() == pwd.getpwnam("nobody").pw_uid or sys.exit(2), 60) != 0:
        pytest.skip("cannot drop privileges to user nobody here (setuid refused)")


@pytest.mark.slow
def test_read_only_report_folder_as_an_unprivileged_user(tiny_run):
    """A copy of room-tiny, owned by nobody, whose reports/room-tiny/ is chmod 555: the metrics
    stage (its script's work through stage.run) runs as nobody and ends with one message naming
    reports/room-tiny/metrics.json, exit status 1, no traceback, nothing written into the folder."""
    _can_drop_privileges()
    base = Path(tempfile.mkdtemp(prefix="landmarkdb-ro-"))
    try:
        base.chmod(0o755)
        root = Path(shutil.copytree(tiny_run, base / "repo", symlinks=True))
        report = root / "reports" / "room-tiny"
        for f in (report / "metrics.json", sidecar(report / "metrics.json")):
            f.unlink()
        fragments = sorted(str(f.relative_to(root)) for f in (root / "data" / "room-tiny" / "metrics").rglob("*.json"))
        if os.geteuid() == 0:
            user = pwd.getpwnam("nobody")
            for path in [base, *base.rglob("*")]:
                os.chown(path, user.pw_uid, user.pw_gid, follow_symlinks=False)
        report.chmod(0o555)
        before = sorted(os.listdir(report))
        log = root / "data" / "room-tiny" / "logs" / "metrics.log"
        log.unlink(missing_ok=True)

        def metrics_stage() -> None:  # workflow/scripts/metrics.py
            os.chdir(root)
            job = SimpleNamespace(input=fragments, output=["reports/room-tiny/metrics.json"], log=[str(log)],
                                  rule="metrics")
            stage.run(job, lambda sm: write_text(sm.output[0], json.dumps(merge_fragments(sm.input)) + "\n"))

        assert _as_nobody(metrics_stage) == 1
        text = log.read_text()
        assert "Traceback" not in text
        assert [line.split(" ERROR ", 1)[1] for line in error_lines(text)] == [
            "reports/room-tiny/metrics.json: cannot be written: Permission denied"], text
        assert sorted(os.listdir(report)) == before  # no partial, temporary or sidecar file
    finally:
        for path in [base, *base.rglob("*")]:
            if path.is_dir() and not path.is_symlink():
                path.chmod(0o755)
        shutil.rmtree(base)


# --- COLMAP export ------------------------------------------------------------------------------
def test_colmap_export_is_atomic(tiny_run, tmp_path, monkeypatch, capsys):
    data = tiny_run / "data" / "room-tiny"
    out = tmp_path / "export"
    real, calls = colmap_io._image_descriptors, []

    def fail_on_third(*args):
        calls.append(args)
        if len(calls) == 3:  # mid-export: the database copied, two images' descriptors written
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(*args)

    monkeypatch.setattr(colmap_io, "_image_descriptors", fail_on_third)
    assert colmap_io.main(["export", str(data), str(out)]) == 1
    assert capsys.readouterr().err == f"error: {out}: cannot be written: No space left on device\n"
    assert list(tmp_path.iterdir()) == []  # no folder, no hidden temporary sibling

    def crash(*args, **kwargs):
        raise RuntimeError("triangulation crashed")

    monkeypatch.setattr(colmap_io, "_image_descriptors", real)
    monkeypatch.setattr(pycolmap, "triangulate_points", crash)
    with pytest.raises(RuntimeError, match="triangulation crashed"):
        colmap_io.export_model(data, out)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()

    rec = colmap_io.export_model(data, out)
    assert rec.num_reg_images() > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["export", "export.provenance.json"]
    assert verify_file(out)["stage"] == "colmap_io export"
    assert stat.S_IMODE(out.stat().st_mode) == umask_mode(0o777)
    assert pycolmap.Reconstruction(out / "sparse" / "0").num_reg_images() == rec.num_reg_images()
    with pytest.raises(InputError, match=r"export: already exists; choose a new folder"):
        colmap_io.export_model(data, out)
    (out / "database.db").write_bytes(b"")
    with pytest.raises(InputError, match=re.escape(f"{out}: was modified after it was written (its content "
                                                   "does not match the digest in export.provenance.json); make "
                                                   f"it again with: python -m landmarkdb.colmap_io export {data} "
                                                   f"{out} --method ours")):
        verify_file(out)


# --- the CSV files of a tracking recording ------------------------------------------------------
@pytest.fixture
def recording(tiny_run, tmp_path) -> Path:
    """A copy of room-tiny's first trajectory (its images linked)."""
    source = min((tiny_run / "data" / "room-tiny" / "trajectories").iterdir())
    dest = tmp_path / source.name
    dest.mkdir()
    for name in ("frames.csv", "images.csv", "rig.yaml"):
        shutil.copy2(source / name, dest / name)
    (dest / "images").symlink_to(source / "images")
    return dest


def lines_of(path: Path) -> list[str]:
    return path.read_text().splitlines()


def write_lines(path: Path, lines: list[str]) -> None:
    path.write_text("\n".join(lines) + "\n")


def test_recording_reads_a_bom_and_counts_blank_lines(recording):
    plain = read_recording(recording)
    frames = recording / "frames.csv"
    frames.write_bytes(b"\xef\xbb\xbf" + frames.read_bytes())  # a UTF-8 byte order mark
    with_bom = read_recording(recording)
    np.testing.assert_array_equal(with_bom.truth, plain.truth)
    assert with_bom.images.equals(plain.images)

    text = lines_of(frames)
    text[3] = ",".join(v if k != 4 else "fast" for k, v in enumerate(text[3].split(",")))
    write_lines(frames, text[:1] + ["", ""] + text[1:])  # two blank lines after the header
    with pytest.raises(InputError, match=r"frames.csv: line 6: column 'odo_dx' must be a number, "
                                         r"got 'fast'$"):
        read_recording(recording)


@pytest.mark.parametrize(("value", "needle"), [
    (str(2**40), "line 3: column 'frame' = 1099511627776 is out of range (0..2147483647)"),
    ("-1", "line 3: column 'frame' = -1 is out of range (0..2147483647)"),
    ("9" * 5000, "line 3: column 'frame' must be an integer, got '" + "9" * 59),
])
def test_recording_range_checks_integers(recording, value, needle):
    images = recording / "images.csv"
    text = lines_of(images)
    name, _, camera = text[2].split(",")
    text[2] = f"{name},{value},{camera}"
    write_lines(images, text)
    with pytest.raises(InputError) as info:
        read_recording(recording)
    message = str(info.value)
    assert message.startswith(f"{images}: ") and needle in message and len(message) < 300, message


def test_recording_names_a_missing_column_and_a_foreign_encoding(recording):
    images = recording / "images.csv"
    original = images.read_bytes()
    write_lines(images, [",".join(line.split(",")[:2]) for line in lines_of(images)])
    with pytest.raises(InputError, match=re.escape(f"{images}: missing column(s) camera (need image, frame, "
                                                   "camera)")):
        read_recording(recording)
    lines = original.split(b"\n")
    lines[2] = lines[2].replace(b"_c", b"_\xe9", 1)  # Latin-1 e-acute
    images.write_bytes(b"\n".join(lines))
    with pytest.raises(InputError, match=re.escape(f"{images}: line 3: byte 0xe9 is not UTF-8")):
        read_recording(recording)
