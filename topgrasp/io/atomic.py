"""Write files all-or-nothing: one file, or a set of files that belong together.

Every file topgrasp writes goes through `atomic_output`: the writer fills a hidden temporary
file next to the target (`.<name>.tmp<random>`), which replaces the target only once the
writer has finished. Files that belong together (a grasps JSON with its report and graspnet
array; eval's report.json, report.md and figures) are written inside one `output_set()`:
every temporary file is written first, then all are renamed together at its end.

What POSIX allows, and so what is promised:

- A failure before the commit (an exception, a full disk, SIGTERM or SIGINT) removes every
  temporary file and leaves every target as it was.
- Several files cannot be renamed in one atomic step. The commit renames them one after the
  other (microseconds), keeping each old file (a hard link, or renamed aside where the file
  system has none) until the last rename is done: a rename that fails puts the old files
  back. TERM and INT that arrive during the renames are handled once they are done.
- Two processes committing into one directory take turns (an exclusive flock(2) on the
  directory), so what is left is one run's set, whole, never a mix of two.
- Not promised: a reader that opens the files during another process's commit may see a
  mix; a power cut or kill -9 during the commit may leave a mix and hidden `.<name>.tmp*`
  or `.<name>.old*` files (the only way either is left).
- An existing target that is not a regular file (a FIFO, a device such as /dev/null, a
  socket, a directory), or is read-only, is never replaced: `output_problem` says why,
  before the work (the CLI) and again when writing. A symlink to a file stays a symlink:
  the file it points to is replaced.
"""

from __future__ import annotations

import errno
import fcntl
import os
import secrets
import signal
import stat
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from topgrasp.errors import OutputError

_NOT_REGULAR = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def output_problem(path: str | os.PathLike) -> str | None:
    """Why `path` cannot be written as an output file, or None when it can.

    A phrase to follow the path: "it is a FIFO (named pipe), not a regular file", "it is a
    directory", "it is a symlink loop", "it is read-only", "directory 'x' does not exist",
    "directory 'x' is not writable" (root may write anywhere, but not into a read-only file
    system or an immutable directory).
    """
    p = Path(path)
    try:
        st = os.stat(p)  # through symlinks: a link to /dev/null is a device
    except FileNotFoundError:
        st = None
    except OSError as e:
        return "it is a symlink loop" if e.errno == errno.ELOOP else _reason(e).lower()
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            return "it is a directory"
        if not stat.S_ISREG(st.st_mode):
            kind = next((k for test, k in _NOT_REGULAR if test(st.st_mode)), "special")
            return f"it is {kind}, not a regular file"
        if not os.access(p, os.W_OK):
            return "it is read-only (or immutable)"
    parent = (Path(os.path.realpath(p)) if p.is_symlink() else p).parent
    if not parent.is_dir():
        what = "is not a directory" if parent.exists() else "does not exist"
        return f"directory '{parent}' {what}"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"directory '{parent}' is not writable"
    return None


@dataclass(frozen=True)
class _Entry:
    """One file of a commit: `tmp` replaces `target` (a real path), or None removes it."""

    target: Path
    tmp: Path | None
    shown: str  # the path as the caller gave it, for messages


class _Pending:
    """The files an `output_set` has written so far, committed at its end."""

    def __init__(self) -> None:
        self.entries: dict[Path, _Entry] = {}

    def add(self, entry: _Entry) -> None:
        earlier = self.entries.pop(entry.target, None)  # written twice: the last one counts
        if earlier is not None and earlier.tmp is not None:
            earlier.tmp.unlink(missing_ok=True)
        self.entries[entry.target] = entry

    def discard(self) -> None:
        for entry in self.entries.values():
            if entry.tmp is not None:
                entry.tmp.unlink(missing_ok=True)


_PENDING: ContextVar[_Pending | None] = ContextVar("topgrasp_output_set", default=None)


@contextmanager
def output_set() -> Iterator[None]:
    """Commit every `atomic_output` and `remove_output` inside the block together, at its
    end; if the block raises, none of them (the temporary files are removed, the exception
    propagates). A set inside a set joins it."""
    if _PENDING.get() is not None:
        yield
        return
    pending = _Pending()
    token = _PENDING.set(pending)
    try:
        yield
    except BaseException:
        pending.discard()
        raise
    finally:
        _PENDING.reset(token)
    _commit(list(pending.entries.values()))


@contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write to; on success it becomes `path` (at the end of the
    enclosing `output_set`, if any).

    The temporary file is created empty in the directory of `path`, so the final rename
    stays within one file system. If the body raises, the temporary file is removed and the
    exception propagates; an OSError about the temporary file (disk full, I/O error) becomes
    an OutputError naming `path`.

    Raises OutputError (one line, starting with `path`) when `output_problem` finds one.
    """
    target = Path(path)
    problem = output_problem(target)
    if problem is not None:
        raise OutputError(f"{path}: cannot write: {problem}")
    real = Path(os.path.realpath(target))
    tmp = _create_temp(real, path)
    try:
        yield tmp
        # Flush to disk before the rename, so that a crash cannot leave an empty file
        # under the final name.
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
    except BaseException as e:
        tmp.unlink(missing_ok=True)
        if isinstance(e, OSError) and e.filename in (None, str(tmp)):
            raise OutputError(f"{path}: cannot write: {_reason(e)}") from None
        raise
    entry = _Entry(real, tmp, str(path))
    pending = _PENDING.get()
    if pending is None:
        _commit([entry])
    else:
        pending.add(entry)


def remove_output(path: str | os.PathLike) -> None:
    """Remove the regular file `path` if there is one (at the end of the enclosing
    `output_set`, if any): an output of an earlier run that this one replaces by nothing."""
    entry = _Entry(Path(os.path.realpath(path)), None, str(path))
    pending = _PENDING.get()
    if pending is None:
        _commit([entry])
    else:
        pending.add(entry)


@contextmanager
def new_folder(path: str | os.PathLike) -> Iterator[Path]:
    """Create the folder `path` (and its parents) if missing; remove what was created if
    the block raises, so that a failed run leaves no empty folder behind."""
    folder = Path(path)
    created = [p for p in [folder, *folder.parents] if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{path}: cannot create the folder: {_reason(e)}") from None
    try:
        yield folder
    except BaseException:
        for p in created:  # innermost first; a folder something else wrote into stays
            try:
                p.rmdir()
            except OSError:
                break
        raise


@contextmanager
def parent_folders(paths) -> Iterator[None]:
    """Create the missing folders that would hold `paths` (output files), for the block that
    writes them; afterwards (success or failure) remove those of them still empty, so that a
    run that wrote nothing leaves no folder behind."""
    created: list[Path] = []
    for parent in dict.fromkeys(Path(p).parent for p in paths):
        missing = [q for q in [parent, *parent.parents] if not q.exists()]
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputError(f"{parent}: cannot create the folder: {_reason(e)}") from None
        created += missing
    try:
        yield
    finally:
        for folder in sorted(set(created), key=lambda q: len(q.parts), reverse=True):
            try:
                folder.rmdir()  # innermost first; one something was written into stays
            except OSError:
                pass


def _commit(entries: list[_Entry]) -> None:
    """Put every entry in place, all or none; the temporary files are gone afterwards."""
    try:
        with ExitStack() as stack:
            # The lock first: waiting for another run's commit stays interruptible.
            folders = [
                stack.enter_context(_locked(d)) for d in sorted({e.target.parent for e in entries})
            ]
            stack.enter_context(_signals_held())
            for e in entries:  # again, under the lock: what appeared since is not replaced
                problem = output_problem(e.target) if e.tmp is not None else None
                if problem is not None:
                    raise OutputError(f"{e.shown}: cannot write: {problem}")
            _rename_all([e for e in entries if e.tmp is not None or os.path.isfile(e.target)])
            for fd in folders:
                _fsync(fd)  # the renames themselves survive a crash
    finally:
        for e in entries:
            if e.tmp is not None:
                e.tmp.unlink(missing_ok=True)


def _rename_all(entries: list[_Entry]) -> None:
    """The renames (and removals) of a commit; a failure puts every old file back."""
    if not entries:
        return
    kept: dict[Path, Path] = {}  # target -> its old file, until the last rename is done
    done: list[_Entry] = []
    current = entries[0]
    try:
        if len(entries) > 1:  # a single rename is atomic by itself
            for current in entries:
                if os.path.isfile(current.target):
                    kept[current.target] = _keep(current.target)
        for current in entries:
            if current.tmp is None:
                current.target.unlink(missing_ok=True)  # renamed aside already, or linked
            else:
                os.replace(current.tmp, current.target)
            done.append(current)
    except BaseException as e:
        for entry in done:
            if entry.target not in kept and entry.tmp is not None:
                entry.target.unlink(missing_ok=True)  # new: there was nothing before
        for target, old in kept.items():
            os.replace(old, target)
            old.unlink(missing_ok=True)  # rename(2) does nothing between two links of a file
        if isinstance(e, OSError):
            raise OutputError(f"{current.shown}: cannot write: {_reason(e)}") from None
        raise
    for old in kept.values():
        old.unlink(missing_ok=True)


def _keep(target: Path) -> Path:
    """A hidden second name for the file `target`, so that it can be put back: a hard link,
    or the file itself renamed aside where links are refused (FAT, some network file
    systems; an immutable file refuses both, and that error propagates)."""
    for _ in range(100):
        old = target.with_name(f".{target.name}.old{secrets.token_hex(4)}")
        try:
            os.link(target, old)
        except FileExistsError:
            continue
        except OSError:
            if os.path.lexists(old):
                continue
            os.rename(target, old)
        return old
    raise OutputError(f"{target}: cannot write: no free temporary name in '{target.parent}'")


@contextmanager
def _locked(folder: Path) -> Iterator[int | None]:
    """An exclusive flock on `folder` for the block (None, and no lock, where the file
    system cannot lock a directory: then concurrent runs may mix their sets)."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        yield None
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:
            pass
        yield fd
    finally:
        os.close(fd)  # releases the lock


@contextmanager
def _signals_held() -> Iterator[None]:
    """SIGTERM and SIGINT arriving in the block run their handlers after it, so that a
    commit is never cut half-way. Only the main thread can swap handlers; elsewhere the
    block runs unprotected."""
    held: list[int] = []
    previous: dict[signal.Signals, Any] = {}
    try:
        for sig in (signal.SIGTERM, signal.SIGINT):
            if signal.getsignal(sig) is not None:  # None: set outside Python, cannot restore
                previous[sig] = signal.signal(sig, lambda number, _frame: held.append(number))
    except ValueError:  # not the main thread
        pass
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for number in dict.fromkeys(held):
            signal.raise_signal(number)


def _fsync(fd: int | None) -> None:
    if fd is None:
        return
    try:
        os.fsync(fd)
    except OSError:  # some file systems cannot sync a directory; the data itself is synced
        pass


def _reason(e: OSError) -> str:
    return e.strerror or str(e)


def _create_temp(target: Path, shown) -> Path:
    """Create a new empty hidden file next to `target` and return its path."""
    for _ in range(100):
        tmp = target.with_name(f".{target.name}.tmp{secrets.token_hex(4)}")
        try:
            # Mode 0o666 lets the umask decide the final permissions, as for any new file
            # (tempfile.mkstemp would force 0o600 onto the output).
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        except OSError as e:
            raise OutputError(f"{shown}: cannot write: {_reason(e)}") from None
        os.close(fd)
        return tmp
    raise OutputError(f"{shown}: cannot write: no free temporary name in '{target.parent}'")
