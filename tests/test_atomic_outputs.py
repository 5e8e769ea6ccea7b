"""Nothing half-written: Ctrl-C, SIGTERM, a full disk and a read-only folder leave either
the old output or the new one, never a part, and a one-line error names the path.

The full disk is a small tmpfs in a user and mount namespace (``unshare -rm``) where the
machine allows it, else a mocked write that fails with ENOSPC half-way. The read-only
folder is a read-only tmpfs there too (root ignores permission bits), else a folder without
write permission (when not root). Every wait for a child process has a timeout; nothing is
timed.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from humanbody.cli.main import main
from humanbody.exceptions import InputError
from humanbody.pipeline.demo import DEMO_FILES

TIMEOUT_S = 300  # generous: a loaded 2-core machine; a hang fails, a slow run does not
CLI = [sys.executable, "-m", "humanbody"]
LISTING = "--- left in the folder:"


def _namespaces_work() -> bool:
    if shutil.which("unshare") is None or sys.platform != "linux":
        return False
    probe = 'd=$(mktemp -d) && mount -t tmpfs -o size=16k tmpfs "$d" && umount "$d"; rmdir "$d"'
    try:
        result = subprocess.run(
            ["unshare", "-rm", "sh", "-c", probe], capture_output=True, timeout=30
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return result.returncode == 0


NAMESPACES = _namespaces_work()


def _in_tmpfs(folder: Path, options: str, args: list[str]) -> tuple[int, str, list[str]]:
    """Run ``humanbody ARGS`` in ``folder`` with a tmpfs (``options``) mounted on it, in a
    namespace of its own; returns the exit code, stderr and what is left in the tmpfs."""
    script = (
        'mount -t tmpfs -o "$1" tmpfs "$2" || exit 99\n'
        'cd "$2" && shift 2\n'
        '"$@"\n'
        "rc=$?\n"
        f'echo "{LISTING}"\n'
        "find . -mindepth 1 | sort\n"
        "exit $rc\n"
    )
    folder.mkdir(parents=True, exist_ok=True)
    result = subprocess.run(
        ["unshare", "-rm", "sh", "-c", script, "sh", options, str(folder), *CLI, *args],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
    )
    assert result.returncode != 99, result.stderr
    left = result.stdout.split(LISTING, 1)[1].split()
    return result.returncode, result.stderr, left


def _one_line_error(stderr: str, *words: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert "error" in lines[0] and all(w in lines[0] for w in words), lines[0]
    return lines[0]


def _full_disk_mock(monkeypatch, after_bytes: int = 100):
    """Every write of the package's own fails with ENOSPC after ``after_bytes`` bytes
    (what a full disk does), leaving the partial bytes behind for the code to clean."""
    from humanbody import staging

    def write_new(path, data):
        with open(path, "xb") as handle:
            handle.write(data[:after_bytes])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(staging, "write_new", write_new)


def _params_file(folder: Path) -> Path:
    """A ``tune --json`` file, so that ``inverse --params`` needs no tuning."""
    from humanbody.contact.params import ContactParams
    from humanbody.pipeline.documents import contact_params_document

    path = folder / "tune.json"
    contact = ContactParams(5.0e4, 5.0e4, 300.0, 300.0)
    path.write_text(json.dumps({"params": contact_params_document(contact, np.zeros((4, 2)))}))
    return path


# --- Ctrl-C and SIGTERM during `humanbody demo` ------------------------------------------


def _start_demo(parent: Path, *args: str, log: Path) -> subprocess.Popen:
    with open(log, "w") as stderr:
        return subprocess.Popen(
            [*CLI, "demo", "--out", "demo", *args],
            cwd=parent,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            preexec_fn=_ctrl_c_live,
        )


def _ctrl_c_live() -> None:
    """A shell may start background jobs with SIGINT ignored; Ctrl-C must be live here."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for_staging(parent: Path, process: subprocess.Popen) -> Path:
    """The staging folder, once the demo has written its first file into it."""
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        written = list(parent.glob(".demo.partial-*/winter.urdf"))
        if written:
            return written[0].parent
        assert process.poll() is None, "the demo ended before writing"
        time.sleep(0.05)
    raise AssertionError("the demo wrote nothing in time")


def _interrupt_demo(parent: Path, signum: int, *args: str, log: Path) -> tuple[int, str]:
    process = _start_demo(parent, *args, log=log)
    try:
        _wait_for_staging(parent, process)
        process.send_signal(signum)
        code = process.wait(timeout=TIMEOUT_S)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=TIMEOUT_S)
    return code, log.read_text()


@pytest.mark.parametrize(
    ("signum", "code", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
    ids=["SIGINT", "SIGTERM"],
)
def test_signal_during_demo_leaves_nothing(tmp_path, signum, code, word):
    parent = tmp_path / "work"
    parent.mkdir()
    returned, log = _interrupt_demo(parent, signum, log=tmp_path / "demo.log")
    assert returned == code, log
    assert log.strip().splitlines()[-1] == f"humanbody demo: {word}", log
    assert "Traceback" not in log
    assert list(parent.iterdir()) == []


@pytest.mark.slow
def test_rerun_after_sigterm_needs_no_force_and_force_keeps_the_old_until_done(tmp_path):
    """SIGTERM, then the rerun without --force completes (the one full demo of this file,
    its log free of carriage returns); --force interrupted leaves the old folder whole."""
    parent = tmp_path / "work"
    parent.mkdir()
    returned, log = _interrupt_demo(parent, signal.SIGTERM, log=tmp_path / "first.log")
    assert returned == 143 and list(parent.iterdir()) == [], log

    with open(tmp_path / "rerun.log", "w") as stderr:
        rerun = subprocess.run(
            [*CLI, "demo", "--out", "demo"],
            cwd=parent,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            timeout=3 * TIMEOUT_S,
        )
    log = (tmp_path / "rerun.log").read_text()
    assert rerun.returncode == 0, log
    assert "\r" not in log  # a log file gets the step lines, not the progress bar's updates
    assert "[1/6]" in log and "wrote 11 files" in log
    out = parent / "demo"
    for name in DEMO_FILES:
        assert (out / name).is_file(), name
    assert sorted(p.name for p in parent.iterdir()) == ["demo"]
    before = {name: (out / name).read_bytes() for name in DEMO_FILES}

    assert main(["demo", "--out", str(out)]) == 1  # not empty: refused, untouched

    returned, log = _interrupt_demo(parent, signal.SIGTERM, "--force", log=tmp_path / "force.log")
    assert returned == 143, log
    assert sorted(p.name for p in parent.iterdir()) == ["demo"]
    assert {name: (out / name).read_bytes() for name in DEMO_FILES} == before


# --- a full disk ---------------------------------------------------------------------------


def test_full_disk_urdf_writes_both_or_neither(tmp_path, monkeypatch, capsys):
    """16 KiB: room for the URDF (11 kB) but not for its mesh as well: neither is left."""
    if NAMESPACES:
        code, stderr, left = _in_tmpfs(tmp_path / "disk", "size=16k", ["urdf", "--out", "b.urdf"])
        assert code == 1, stderr
        _one_line_error(stderr, "No space left on device", "unit_sphere.obj")
        assert left == []
        code, stderr, left = _in_tmpfs(tmp_path / "disk", "size=64k", ["urdf", "--out", "b.urdf"])
        assert code == 0 and left == ["./b.urdf", "./meshes", "./meshes/unit_sphere.obj"]
        return
    _full_disk_mock(monkeypatch)
    assert main(["urdf", "--out", str(tmp_path / "b.urdf")]) == 1
    _one_line_error(capsys.readouterr().err, "No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_full_disk_inverse_csv_leaves_no_partial_file(tmp_path, monkeypatch, capsys):
    params = _params_file(tmp_path)
    if NAMESPACES:
        disk = tmp_path / "disk"
        args = ["inverse", "--params", str(params), "--csv", "x.csv"]
        code, stderr, left = _in_tmpfs(disk, "size=8k", args)
        assert code == 1, stderr
        _one_line_error(stderr, "x.csv", "No space left on device")
        assert left == []
        return
    _full_disk_mock(monkeypatch)
    csv = tmp_path / "x.csv"
    csv.write_text("old")
    assert main(["inverse", "--params", str(params), "--csv", str(csv), "--force"]) == 1
    _one_line_error(capsys.readouterr().err, "x.csv", "No space left on device")
    assert csv.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tune.json", "x.csv"]


def test_full_disk_demo_leaves_no_partial_folder(tmp_path, monkeypatch, capsys):
    if NAMESPACES:
        code, stderr, left = _in_tmpfs(tmp_path / "disk", "size=16k", ["demo", "--out", "d"])
        assert code == 1, stderr
        line = _one_line_error(stderr.splitlines()[-1], "No space left on device")
        assert "'d/" in line or "(d/" in line, line  # the path as it would be in the folder
        assert ".partial-" not in line
        assert left == []
        return
    _full_disk_mock(monkeypatch)
    parent = tmp_path / "work"
    parent.mkdir()
    assert main(["demo", "--out", str(parent / "d")]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    _one_line_error(err, "No space left on device")
    assert ".partial-" not in err
    assert list(parent.iterdir()) == []


# --- read-only folders and files in the way ------------------------------------------------


def _read_only_run(tmp_path: Path, args: list[str]) -> tuple[int, str, list[str]]:
    """``humanbody ARGS`` in a read-only folder (exit code, stderr, what is left)."""
    folder = tmp_path / "ro"
    if NAMESPACES:
        return _in_tmpfs(folder, "ro", args)
    if os.geteuid() == 0:
        pytest.skip("as root without user namespaces, no folder is read-only")
    folder.mkdir()
    folder.chmod(0o555)
    try:
        result = subprocess.run(
            [*CLI, *args], cwd=folder, capture_output=True, text=True, timeout=TIMEOUT_S
        )
    finally:
        folder.chmod(0o755)
    return result.returncode, result.stderr, [f"./{p.name}" for p in folder.iterdir()]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["demo", "--out", "d"], ["--out 'd'", "Read-only file system"]),
        (["demo", "--out", "."], ["--out '.'", "cannot write"]),
        (["urdf", "--out", "x.urdf"], ["x.urdf", "Read-only file system"]),
    ],
    ids=["demo into a read-only folder", "demo into an empty read-only folder", "urdf"],
)
def test_read_only_folder(tmp_path, args, words):
    code, stderr, left = _read_only_run(tmp_path, args)
    assert code == 1, stderr
    if not NAMESPACES:  # the permission's message, not the file system's
        words = [w for w in words if w != "Read-only file system"]
    _one_line_error(stderr, *words)
    assert left == []


def test_urdf_where_meshes_is_a_file(tmp_path, capsys):
    (tmp_path / "meshes").write_text("mine")
    assert main(["urdf", "--out", str(tmp_path / "a.urdf")]) == 1
    _one_line_error(capsys.readouterr().err, "meshes", "is a file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["meshes"]


# --- the helpers themselves ------------------------------------------------------------------


def test_staged_folder_replaces_only_when_complete(tmp_path):
    from humanbody.staging import staged_folder

    out = tmp_path / "out"
    out.mkdir()
    (out / "plots").write_text("a file where the new output has a folder")
    with pytest.raises(InputError, match="--force"):
        with staged_folder(out):
            pass
    with pytest.raises(RuntimeError, match="step failed"):
        with staged_folder(out, force=True) as staging:
            (staging / "plots").mkdir()
            raise RuntimeError("step failed")
    assert (out / "plots").read_text().startswith("a file")
    with pytest.raises(KeyboardInterrupt):
        with staged_folder(out, force=True) as staging:
            raise KeyboardInterrupt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    with staged_folder(out, force=True, what="the demo") as staging:
        (staging / "plots").mkdir()
        (staging / "plots" / "a.png").write_bytes(b"png")
    assert (out / "plots" / "a.png").read_bytes() == b"png"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert oct(out.stat().st_mode & 0o777) == oct(0o777 & ~_umask())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_staged_folder_names_the_target_path_in_errors(tmp_path):
    from humanbody.staging import staged_folder

    out = tmp_path / "out"
    with pytest.raises(InputError) as caught:
        with staged_folder(out, what="the demo") as staging:
            raise OSError(errno.ENOSPC, "No space left on device", str(staging / "a.csv"))
    message = str(caught.value)
    assert message == f"the demo cannot be written ({out / 'a.csv'}): No space left on device"
    assert list(tmp_path.iterdir()) == []


def test_figure_written_through_a_temporary(tmp_path):
    from humanbody.plots import _save

    target = tmp_path / "fig.png"
    target.write_bytes(b"old")

    class Figure:
        def savefig(self, path, **kwargs):
            Path(path).write_bytes(b"\x89PNG partial")
            raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(InputError, match=r"fig\.png.*No space left"):
        _save(Figure(), target)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]

    class Good:
        def savefig(self, path, **kwargs):
            Path(path).write_bytes(b"new")

    assert _save(Good(), target) == target and target.read_bytes() == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]
