"""topgrasp.io.atomic: outputs replaced whole or not at all, one file or a set (issue 10).

What is checked: a target that is not a regular file is never replaced; a failure (an
exception, a full disk, a rename refused half-way through a set) leaves every old file as it
was and no temporary file; concurrent commits into one folder never mix their sets; a signal
during the renames waits for them.
"""

from __future__ import annotations

import errno
import os
import signal
import socket
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from topgrasp.errors import OutputError
from topgrasp.io import atomic
from topgrasp.io.atomic import atomic_output, new_folder, output_problem, output_set, remove_output

ROOT = Path(__file__).resolve().parents[2]


def names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def write_set(folder: Path, text: str, files=("a.json", "a.md", "a.npy")) -> None:
    with output_set():
        for name in files:
            with atomic_output(folder / name) as tmp:
                tmp.write_text(f"{text} {name}")


def old_set(folder: Path) -> dict[str, str]:
    for name in ("a.json", "a.md", "a.npy"):
        (folder / name).write_text(f"old {name}")
    return {p.name: p.read_text() for p in folder.iterdir()}


def contents(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in folder.iterdir()}


# ----------------------------------------------------------------------------- what is refused


def special_files(folder: Path) -> dict[str, Path]:
    """A FIFO, a socket and (as root, where mknod works) a character device like /dev/null:
    made in `folder`, so a failing test replaces a temporary node, never a real one."""
    made = {"fifo": folder / "fifo"}
    os.mkfifo(made["fifo"])
    made["socket"] = folder / "socket"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(made["socket"]))
    sock.close()
    try:
        os.mknod(folder / "null", 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        made["device"] = folder / "null"
    except (PermissionError, OSError):
        pass
    link = folder / "link-to-fifo"
    link.symlink_to(made["fifo"])
    made["symlink to a fifo"] = link
    return made


def test_a_target_that_is_not_a_regular_file_is_refused_and_kept(tmp_path):
    for kind, path in special_files(tmp_path).items():
        mode = os.stat(path).st_mode
        problem = output_problem(path)
        assert problem is not None and "not a regular file" in problem, (kind, problem)
        with pytest.raises(OutputError, match="not a regular file") as info:
            with atomic_output(path) as tmp:
                tmp.write_text("x")
        assert str(path) in str(info.value)
        assert os.stat(path).st_mode == mode, kind  # the node itself, untouched
    assert not [n for n in names(tmp_path) if ".tmp" in n]


def test_a_directory_a_symlink_loop_and_a_missing_folder_are_named(tmp_path):
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    (tmp_path / "dir").mkdir()
    assert output_problem(tmp_path / "loop1") == "it is a symlink loop"
    assert output_problem(tmp_path / "dir") == "it is a directory"
    assert "does not exist" in output_problem(tmp_path / "no" / "x.json")
    assert output_problem(tmp_path / "new.json") is None


def test_a_symlink_to_a_file_stays_a_symlink(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    with atomic_output(link) as tmp:
        tmp.write_text("new")
    assert link.is_symlink() and real.read_text() == "new"
    assert names(tmp_path) == ["link.json", "real.json"]


def test_a_read_only_target_is_refused(tmp_path, monkeypatch):
    # Root may write a file of mode 0444, so what os.access says is what counts: it says no
    # for an immutable file even to root (chattr +i is tried below where it works).
    target = tmp_path / "x.json"
    target.write_text("mine")
    real_access = os.access
    monkeypatch.setattr(
        os,
        "access",
        lambda p, mode, **kw: False if Path(p) == target else real_access(p, mode, **kw),
    )
    with pytest.raises(OutputError, match="read-only"):
        with atomic_output(target) as tmp:
            tmp.write_text("new")
    assert target.read_text() == "mine" and names(tmp_path) == ["x.json"]


def chattr(flag: str, path: Path) -> bool:
    try:
        return subprocess.run(["chattr", flag, str(path)], capture_output=True).returncode == 0
    except FileNotFoundError:
        return False


def test_an_immutable_target_in_a_set_changes_nothing(tmp_path):
    before = old_set(tmp_path)
    if not chattr("+i", tmp_path / "a.md"):
        pytest.skip("chattr +i is not available here (not root, or the file system lacks it)")
    try:
        with pytest.raises(OutputError, match="a.md"):
            write_set(tmp_path, "new")
    finally:
        chattr("-i", tmp_path / "a.md")
    assert contents(tmp_path) == before


# ----------------------------------------------------------------------------- failures


def test_a_full_disk_names_the_file_and_keeps_the_old_one(tmp_path, monkeypatch):
    target = tmp_path / "x.json"
    target.write_text("earlier result")

    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(OutputError, match="No space left on device") as info:
        with atomic_output(target) as tmp:
            tmp.write_text("x")
    assert str(info.value).startswith(f"{target}: ")
    monkeypatch.undo()
    assert target.read_text() == "earlier result" and names(tmp_path) == ["x.json"]


def test_an_oserror_about_another_file_is_not_blamed_on_the_output(tmp_path):
    with pytest.raises(FileNotFoundError):
        with atomic_output(tmp_path / "x.json"):
            open(tmp_path / "elsewhere")
    assert names(tmp_path) == []


def test_a_set_is_committed_whole(tmp_path):
    old_set(tmp_path)
    write_set(tmp_path, "new")
    assert contents(tmp_path) == {n: f"new {n}" for n in ("a.json", "a.md", "a.npy")}


def test_a_failure_while_writing_a_set_keeps_the_old_set(tmp_path):
    before = old_set(tmp_path)
    with pytest.raises(RuntimeError):
        with output_set():
            with atomic_output(tmp_path / "a.json") as tmp:
                tmp.write_text("new")
            raise RuntimeError("the report could not be made")
    assert contents(tmp_path) == before


def fail_nth_replace(monkeypatch, n: int, code: int) -> None:
    """os.replace fails with errno `code` at its n-th call (a rename refused mid-commit)."""
    real_replace, calls = os.replace, []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == n:
            raise OSError(code, os.strerror(code))
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)


@pytest.mark.parametrize("links", [True, False], ids=["hard links", "no hard links"])
def test_a_rename_refused_half_way_puts_the_old_set_back(tmp_path, monkeypatch, links):
    before = old_set(tmp_path)
    if not links:  # FAT and some network file systems: the old files are renamed aside
        monkeypatch.setattr(
            os,
            "link",
            lambda *a, **k: (_ for _ in ()).throw(OSError(errno.EPERM, "Operation not permitted")),
        )
    fail_nth_replace(monkeypatch, 2, errno.EIO)
    with pytest.raises(OutputError, match="a.md: cannot write: Input/output error"):
        write_set(tmp_path, "new")
    assert contents(tmp_path) == before  # a.json put back, no temporary or kept file left


def test_a_new_set_that_fails_half_way_leaves_nothing(tmp_path, monkeypatch):
    fail_nth_replace(monkeypatch, 3, errno.ENOSPC)
    with pytest.raises(OutputError, match="a.npy"):
        write_set(tmp_path, "new")
    assert names(tmp_path) == []


def test_a_target_that_became_a_fifo_meanwhile_is_not_replaced(tmp_path):
    with pytest.raises(OutputError, match="FIFO"):
        with output_set():
            with atomic_output(tmp_path / "a.json") as tmp:
                tmp.write_text("new")
            os.mkfifo(tmp_path / "a.json")  # after the first check: the commit checks again
    assert stat.S_ISFIFO(os.stat(tmp_path / "a.json").st_mode)
    assert names(tmp_path) == ["a.json"]


def test_removal_in_a_set_waits_for_the_commit(tmp_path):
    before = old_set(tmp_path)
    with pytest.raises(RuntimeError):
        with output_set():
            remove_output(tmp_path / "a.npy")
            assert (tmp_path / "a.npy").exists()
            raise RuntimeError
    assert contents(tmp_path) == before
    with output_set():
        remove_output(tmp_path / "a.npy")
        remove_output(tmp_path / "never-was.png")
    assert names(tmp_path) == ["a.json", "a.md"]


def test_a_new_folder_is_removed_when_the_block_fails(tmp_path):
    with pytest.raises(RuntimeError):
        with new_folder(tmp_path / "a" / "b"):
            raise RuntimeError
    assert names(tmp_path) == []
    (tmp_path / "kept").mkdir()
    with pytest.raises(RuntimeError):
        with new_folder(tmp_path / "kept"):
            raise RuntimeError
    assert names(tmp_path) == ["kept"]


# ----------------------------------------------------------------------------- signals, rivals


def test_a_signal_during_the_renames_waits_for_the_last_one(tmp_path, monkeypatch):
    before = old_set(tmp_path)
    real_replace = os.replace
    got = []

    def signalled(src, dst):
        if not got:
            got.append("sent")
            os.kill(os.getpid(), signal.SIGTERM)  # handled only once the set is in place
        return real_replace(src, dst)

    class Stop(BaseException):
        pass

    def handler(number, frame):
        raise Stop

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        monkeypatch.setattr(os, "replace", signalled)
        with pytest.raises(Stop):
            write_set(tmp_path, "new")
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert contents(tmp_path) == {n: f"new {n}" for n in before}
    assert signal.getsignal(signal.SIGTERM) is previous


RIVAL = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    from topgrasp.io.atomic import atomic_output, output_set

    folder, me, start = Path(sys.argv[1]), sys.argv[2], float(sys.argv[3])
    real_replace = os.replace

    def slow(src, dst):
        real_replace(src, dst)
        time.sleep(0.08 if me == "first" else 0.01)

    # "first" commits slowly, "second" quickly 10 ms later: unlocked, "second" would rename
    # a.json after "first" and a.md, a.npy before it, leaving a mixed set (it does, with
    # atomic._locked made a no-op)
    os.replace = slow
    for round in range(4):
        with output_set():
            for name in ("a.json", "a.md", "a.npy"):
                with atomic_output(folder / name) as tmp:
                    tmp.write_text(me)
            time.sleep(max(0.0, start + 0.5 * round + (me == "second") * 0.01 - time.time()))
""")


def test_concurrent_runs_never_leave_a_mixed_set(tmp_path):
    import time

    start = time.time() + 1.5  # both processes have imported by then
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    rivals = [
        subprocess.Popen([sys.executable, "-c", RIVAL, str(tmp_path), me, str(start)], env=env)
        for me in ("first", "second")
    ]
    assert [p.wait(timeout=60) for p in rivals] == [0, 0]
    left = contents(tmp_path)
    assert sorted(left) == ["a.json", "a.md", "a.npy"]
    assert len(set(left.values())) == 1, left  # one run's set, whole


def test_commit_without_a_lockable_folder_still_works(tmp_path, monkeypatch):
    monkeypatch.setattr(
        atomic.fcntl,
        "flock",
        lambda *a: (_ for _ in ()).throw(OSError(errno.ENOLCK, "No locks available")),
    )
    write_set(tmp_path, "new")
    assert contents(tmp_path) == {n: f"new {n}" for n in ("a.json", "a.md", "a.npy")}
