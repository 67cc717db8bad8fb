"""Results are written atomically (planner/_atomic.py): the file is synced to disk before it is
renamed into place and the directory after, so a crash or a power cut leaves the previous file or
the new one, never a part; a writer that fails leaves the previous file and no temporary one."""

from __future__ import annotations

import os
import stat

import pytest

from planner import _atomic
from planner._atomic import write_atomic


def _spy(monkeypatch) -> list[tuple[str, str]]:
    """Record os.fsync (of which path) and os.replace, in order, as they really run."""
    calls: list[tuple[str, str]] = []
    fsync, replace = os.fsync, os.replace

    def synced(fd):
        calls.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        return fsync(fd)

    def replaced(src, dst):
        calls.append(("replace", str(dst)))
        return replace(src, dst)

    monkeypatch.setattr(_atomic.os, "fsync", synced)
    monkeypatch.setattr(_atomic.os, "replace", replaced)
    return calls


def test_a_result_is_synced_then_renamed_then_its_directory_synced(tmp_path, monkeypatch):
    """The order of the system calls: fsync of the temporary file (in the destination's
    directory), the rename onto the destination, fsync of the directory; the content is the
    data and the mode that of an ordinary file (0666 less the umask, not mkstemp's 0600).
    Damaged: Path.write_text, which is not atomic, makes none of these calls."""
    calls = _spy(monkeypatch)
    target = tmp_path / "summary.json"
    write_atomic(target, '{"a": 1}\n')
    assert [c[0] for c in calls] == ["fsync", "replace", "fsync"]
    assert os.path.dirname(calls[0][1]) == str(tmp_path) and calls[0][1].endswith(".tmp")
    assert calls[1][1] == str(target) and calls[2][1] == str(tmp_path)
    assert target.read_text() == '{"a": 1}\n'
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask
    calls.clear()
    (tmp_path / "plain.json").write_text("{}")
    assert calls == []


def test_a_writer_that_fails_leaves_the_previous_file_and_no_temporary_one(tmp_path, monkeypatch):
    """A writer function raising half-way: the previous content stays, nothing was renamed or
    left behind. Damaged: the same half-way writer on the file itself leaves half a file."""
    calls = _spy(monkeypatch)
    target = tmp_path / "points.parquet"
    target.write_bytes(b"previous")

    def half(f):
        f.write(b"half of a ")
        raise RuntimeError("the writer died")

    with pytest.raises(RuntimeError, match="died"):
        write_atomic(target, half)
    assert target.read_bytes() == b"previous" and sorted(os.listdir(tmp_path)) == ["points.parquet"]
    assert not any(c[0] == "replace" for c in calls)
    with open(target, "wb") as f, pytest.raises(RuntimeError):
        half(f)
    assert target.read_bytes() == b"half of a "
