"""Write files all-or-nothing.

Every file topgrasp writes goes through `atomic_output`: the writer fills a hidden temporary
file next to the target, which replaces the target only once the writer has finished. A
failure half-way therefore never leaves a half-written output, and never destroys a file
that was there before.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from topgrasp.errors import InputError


@contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write to; on success it becomes `path`.

    The temporary file (`.<name>.tmp<random>`) is created empty in the directory of `path`,
    so the final `os.replace` is an atomic rename within one file system. If the body
    raises, the temporary file is removed and the exception propagates unchanged.

    Raises InputError if the parent directory does not exist, or `path` is a directory.
    """
    target = Path(path)
    parent = target.parent
    if not parent.is_dir():
        what = "is not a directory" if parent.exists() else "does not exist"
        raise InputError(f"{path}: cannot write: directory '{parent}' {what}")
    if target.is_dir():
        raise InputError(f"{path}: cannot write: it is a directory")

    tmp = _create_temp(target)
    try:
        yield tmp
        # Flush to disk before the rename, so that a crash cannot leave an empty file
        # under the final name.
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _create_temp(target: Path) -> Path:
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
            raise InputError(f"{target}: cannot write: {e.strerror}") from None
        os.close(fd)
        return tmp
    raise InputError(f"{target}: cannot write: no free temporary name in '{target.parent}'")
