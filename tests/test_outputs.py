"""Outputs that never destroy anything (issue 12), at the library level: what an output path is
(regular file, symlink, device, FIFO), the registry of temporary files, disk-full errors, the
same-file and writability checks.  The command-line behaviour is in test_cli_safety.py."""
from __future__ import annotations

import errno
import os
import stat
import subprocess
import threading

import pytest
from conftest import as_nobody

from anisonav.errors import InputError
from anisonav.interrupts import Interrupted, interrupts_raised, signals_held
from anisonav.io.atomic import (
    OutputError,
    atomic_outputs,
    live_temporaries,
    output_kind,
    remove_temporaries,
    write_bytes_atomic,
)
from anisonav.io.paths import check_outputs, check_writable, file_identity, same_file


def mknod_char(path, major, minor):
    """A character device node in a temporary folder (``/dev/null`` is 1,3, ``/dev/full`` 1,7);
    skipped where creating device nodes is not permitted."""
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(major, minor))
    except (PermissionError, OSError) as err:
        pytest.skip(f"cannot create a device node here: {err}")
    return str(path)


# -- what a path is ----------------------------------------------------------------------------

def test_regular_file_is_replaced_atomically_and_keeps_nothing_else(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    inode = target.stat().st_ino
    write_bytes_atomic(target, b"new")
    assert target.read_bytes() == b"new" and target.stat().st_ino != inode  # renamed over
    assert os.listdir(tmp_path) == ["out.txt"] and live_temporaries() == []


def test_symlink_stays_a_link_and_its_target_gets_the_bytes(tmp_path):
    real = tmp_path / "real.geojson"
    real.write_text("old")
    link = tmp_path / "link.geojson"
    link.symlink_to(real)
    assert output_kind(link) == ("file", str(real))
    write_bytes_atomic(link, b"new")
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_bytes() == b"new"
    assert sorted(os.listdir(tmp_path)) == ["link.geojson", "real.geojson"]


def test_dangling_symlink_creates_its_target(tmp_path):
    (tmp_path / "sub").mkdir()
    link = tmp_path / "link.txt"
    link.symlink_to(tmp_path / "sub" / "made.txt")
    write_bytes_atomic(link, b"x")
    assert link.is_symlink() and (tmp_path / "sub" / "made.txt").read_bytes() == b"x"


def test_fifo_is_written_through(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
    reader.start()
    write_bytes_atomic(fifo, b"through the pipe")
    reader.join(10)
    assert got == [b"through the pipe"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and live_temporaries() == []


def test_character_device_is_written_through_not_replaced(tmp_path):
    null = mknod_char(tmp_path / "null", 1, 3)
    assert output_kind(null)[0] == "stream"
    write_bytes_atomic(null, b"discarded")
    assert stat.S_ISCHR(os.stat(null).st_mode)  # still the device
    assert os.listdir(tmp_path) == ["null"] and live_temporaries() == []


def test_full_device_is_a_one_line_output_error_and_earlier_outputs_stay(tmp_path):
    full = mknod_char(tmp_path / "full", 1, 7)  # every write: ENOSPC
    kept = tmp_path / "kept.txt"
    kept.write_text("old")
    with pytest.raises(OutputError, match=r"cannot write .*full: No space left on device"):
        with atomic_outputs() as out:
            out.path(kept).write_text("new")
            out.path(full).write_bytes(b"x" * 10000)
    # The regular file was renamed (it is whole) before the device refused its bytes.
    assert kept.read_text() == "new"
    assert stat.S_ISCHR(os.stat(full).st_mode) and live_temporaries() == []


def test_enospc_while_writing_leaves_the_destination_untouched(tmp_path, monkeypatch):
    target = tmp_path / "out.bin"
    target.write_bytes(b"old")
    with pytest.raises(OutputError) as info:
        with atomic_outputs() as out:
            out.path(target).write_bytes(b"partial")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert "out.bin" in str(info.value) and "\n" not in str(info.value)
    assert info.value.exit_code == 1
    assert target.read_bytes() == b"old" and os.listdir(tmp_path) == ["out.bin"]


def test_directory_and_missing_directory_refused(tmp_path):
    with pytest.raises(InputError, match="is a directory"):
        output_kind(tmp_path)
    with pytest.raises(InputError, match="does not exist"):
        output_kind(tmp_path / "no" / "x.txt")


# -- the registry and signals ------------------------------------------------------------------

def test_registry_tracks_live_temporaries_and_removes_them(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_outputs() as out:
            tmp = out.path(tmp_path / "a.tif")
            tmp.write_bytes(b"x")
            (tmp.parent / (tmp.name + ".aux.xml")).write_text("<PAM/>")  # a GDAL sidecar
            assert live_temporaries() == [str(tmp)]
            remove_temporaries()  # what a signal handler does first
            assert not tmp.exists() and live_temporaries() == []
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


def test_interrupts_raised_turns_signals_into_interrupted():
    import signal

    # SIGHUP at its default, as from a terminal, even when the suite runs under nohup (which
    # ignores it, and interrupts_raised then rightly keeps it ignored)
    previous = signal.signal(signal.SIGHUP, signal.SIG_DFL)
    try:
        with interrupts_raised():
            with pytest.raises(Interrupted) as info:
                os.kill(os.getpid(), signal.SIGHUP)
                for _ in range(1000):  # the handler runs between bytecodes
                    pass
        assert info.value.exit_code == 129 and info.value.name == "SIGHUP"
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_DFL
    finally:
        signal.signal(signal.SIGHUP, previous)


def test_signals_held_until_the_block_ends():
    import signal

    with interrupts_raised():
        with pytest.raises(Interrupted):
            with signals_held():
                os.kill(os.getpid(), signal.SIGTERM)
                done = True  # reached: the signal waits
            assert done
            for _ in range(1000):
                pass


# -- the same file, and writability ------------------------------------------------------------

def test_same_file_by_identity(tmp_path):
    a = tmp_path / "map.tif"
    a.write_bytes(b"x")
    (tmp_path / "hard.tif").hardlink_to(a)
    (tmp_path / "soft.tif").symlink_to(a)
    (tmp_path / "sub").mkdir()
    for other in ("hard.tif", "soft.tif", "./map.tif", "sub/../map.tif"):
        assert same_file(a, tmp_path / other), other
    assert not same_file(a, tmp_path / "other.tif")
    # Paths that do not exist yet: the same when their resolved directory and name are.
    (tmp_path / "alias").symlink_to(tmp_path / "sub")
    assert same_file(tmp_path / "sub" / "new.png", tmp_path / "alias" / "new.png")
    assert not same_file(tmp_path / "sub" / "new.png", tmp_path / "sub" / "new2.png")
    assert file_identity("-") is None and file_identity("s3://bucket/x.tif") is None


def test_check_outputs_names_both_paths(tmp_path):
    legend = tmp_path / "legend.yaml"
    legend.write_text("units: []")
    with pytest.raises(InputError) as info:
        check_outputs({"--legend": legend}, {"--png": os.path.join(tmp_path, ".", "legend.yaml")})
    assert str(info.value).startswith(f"--png {tmp_path}/./legend.yaml is the same file as "
                                      f"--legend {legend}")
    with pytest.raises(InputError, match=r"--plot .*p\.png and --png .*p\.png are the same file"):
        check_outputs({}, [("--png", str(tmp_path / "p.png")), ("--plot", str(tmp_path / "p.png"))])
    check_outputs({"--legend": legend}, {"-o": "-", "--png": str(tmp_path / "p.png")})


def test_check_outputs_allows_a_device_twice(tmp_path):
    null = mknod_char(tmp_path / "null", 1, 3)
    check_outputs({}, [("-o", null), ("--png", null)])


def test_check_writable_refuses_missing_and_directory(tmp_path):
    with pytest.raises(InputError, match=r"^-o .*: directory .* does not exist$"):
        check_writable(tmp_path / "no" / "x.geojson", "-o")
    with pytest.raises(InputError, match="is a directory"):
        check_writable(tmp_path, "--png")
    check_writable(tmp_path / "no" / "x.geojson", "batch", create_dirs=True)


@pytest.fixture()
def shared_tmp(tmp_path_factory):
    """A temporary folder that the unprivileged child can enter (pytest's are 0700)."""
    import tempfile

    path = tempfile.mkdtemp(prefix="anisonav-test-")
    os.chmod(path, 0o777)
    yield path
    subprocess.run(["rm", "-rf", path], check=False)


def _check_writable_message(path):
    try:
        check_writable(path, "-o")
    except InputError as err:
        return f"refused: {err}"
    return "accepted"


def test_unwritable_directory_is_bad_input_for_an_unprivileged_user(shared_tmp):
    locked = os.path.join(shared_tmp, "locked")
    os.mkdir(locked, 0o555)
    out = as_nobody(_check_writable_message, os.path.join(locked, "out.geojson"))
    assert out == (f"refused: -o {locked}/out.geojson: no permission to create files in "
                   f"{locked}"), out
    out = as_nobody(_check_writable_message, os.path.join(locked, "new", "deeper", "x.png"))
    assert out.startswith(f"refused: -o {locked}/new/deeper/x.png: directory"), out
    writable = os.path.join(shared_tmp, "open")
    os.mkdir(writable)
    os.chmod(writable, 0o777)
    assert as_nobody(_check_writable_message, os.path.join(writable, "x.png")) == "accepted"


# -- the batch report on a full disk -------------------------------------------------------------

def _record(i, error=""):
    from anisonav.batch.report import JobRecord

    return JobRecord(job=f"job-{i}", status="failed" if error else "ok", exit_code=2 if error else 0,
                     cost=[float(i)], length=[2.0 * i], error=error)


def test_report_line_cut_by_a_full_disk_is_taken_back(tmp_path, monkeypatch):
    import anisonav.batch.report as report

    path = tmp_path / "report.csv"
    writer = report.ReportWriter(path)
    writer.write(_record(1))
    real = os.write

    def half_then_full(fd, data):
        real(fd, bytes(data[: len(data) // 2]))
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(report.os, "write", half_then_full)
    with pytest.raises(OutputError, match=r"cannot write the report .*report\.csv: No space left"):
        writer.write(_record(2, error="x" * 200))
    monkeypatch.setattr(report.os, "write", real)
    writer.close()
    lines = path.read_text().splitlines(keepends=True)
    assert len(lines) == 2 and all(line.endswith("\n") for line in lines)
    assert lines[1].startswith("job-1,") and ",ok,0," in lines[1]  # the whole first row


@pytest.fixture()
def tiny_disk(tmp_path):
    """A 64 KiB tmpfs (root only; skipped elsewhere)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    if os.geteuid() != 0 or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
            capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here")
    yield mount
    subprocess.run(["umount", str(mount)], check=False)


def test_report_on_a_really_full_disk_keeps_whole_lines(tiny_disk):
    import csv

    from anisonav.batch.report import FIELDS, ReportWriter

    writer = ReportWriter(tiny_disk / "report.csv")
    with pytest.raises(OutputError):
        for i in range(10000):
            writer.write(_record(i, error="e" * (i % 500)))
    writer.close()
    text = (tiny_disk / "report.csv").read_text()
    assert text.endswith("\n") and len(text) > 30000
    rows = list(csv.reader(text.splitlines()))
    assert rows[0] == list(FIELDS) and all(len(row) == len(FIELDS) for row in rows)


def test_atomic_output_on_a_really_full_disk_keeps_the_old_file(tiny_disk):
    old = tiny_disk / "out.bin"
    old.write_bytes(b"old")
    with pytest.raises(OutputError, match="No space left on device"):
        write_bytes_atomic(old, b"x" * 200_000)
    assert old.read_bytes() == b"old" and os.listdir(tiny_disk) == ["out.bin"]
