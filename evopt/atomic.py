"""Output files are precious: checked before any work, written atomically, one writer at a time.

- :func:`check_output` refuses, in one line, an output that is a directory (or a file where a
  folder is wanted), a device or pipe, a symbolic link (give the target's own path), an input of
  the run, or one whose folder is missing or read-only;
- :func:`atomic_path` / :func:`write_text` write a temporary file in the target's folder and
  rename it over the target only when it is complete, so an interrupted or failed write never
  replaces a good file (and an I/O failure, a full disk included, is one line, not a traceback);
- :func:`output_lock` holds an advisory lock (``fcntl.flock`` on ``.NAME.lock`` beside the output)
  so that a second writer of the same output stops with one line naming the first.
"""

from __future__ import annotations

import fcntl
import os
import stat
import tempfile
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError


def check_output(path: str | Path, inputs: Iterable[str | Path] = (), folder: bool = False, what: str = "--out") -> Path:
    """``path`` if evopt may write it (a file, or with ``folder`` a folder it may create)."""
    path = Path(path)
    if path.is_symlink():
        raise InputError(what, str(path), f"is a symbolic link: give the path it points to ({os.path.realpath(path)})")
    if path.exists():
        mode = path.stat().st_mode
        if folder and not stat.S_ISDIR(mode):
            raise InputError(what, str(path), "is a file, not a folder")
        if not folder and stat.S_ISDIR(mode):
            raise InputError(what, str(path), "is a directory: give a file name inside it")
        if not folder and not stat.S_ISREG(mode):
            raise InputError(what, str(path), "is not a regular file (a device or a pipe): give a file name")
        for source in inputs:
            if source and Path(source).exists() and os.path.samefile(path, source):
                raise InputError(what, str(path), f"is an input of this run ({source}): writing it would destroy it")
    parent = path.absolute().parent
    if not parent.exists():
        raise InputError(what, str(path), f"its folder {parent} does not exist")
    if not parent.is_dir():
        raise InputError(what, str(path), f"{parent} is a file, not a folder")
    target = path if folder and path.exists() else parent
    if not os.access(target, os.W_OK | os.X_OK):
        raise InputError(what, str(path), f"cannot write in {target}: permission denied")
    return path


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` in one rename."""
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; results are ordinary files
        yield tmp
        os.replace(tmp, path)
    except OSError as err:
        raise InputError(str(path), None, f"cannot write ({err.strerror or err})") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path: str | Path, text: str) -> Path:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
    return Path(path)


def lock_path(path: str | Path) -> Path:
    """The lock file of an output (a file or a folder): ``.NAME.lock`` beside it."""
    path = Path(path)
    return path.absolute().with_name(f".{path.absolute().name}.lock")


@contextmanager
def output_lock(path: str | Path, folder: bool = False, what: str = "--out"):
    """Hold the advisory lock of output ``path`` (a file, or a folder) while the block runs."""
    if folder:
        Path(path).mkdir(exist_ok=True)
    lock = lock_path(path)
    try:
        handle = open(lock, "a+")
    except OSError as err:
        raise InputError(what, str(path), f"cannot create its lock file {lock} ({err.strerror})") from None
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise InputError(what, str(path), f"is being written by {holder}: wait for it to finish or choose another output") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"evopt (pid {os.getpid()})")
        handle.flush()
        yield
    finally:
        handle.close()
