"""Writing user files safely: whole or not at all, never over a file unasked, never through a
link, one writer at a time.

* Every output is written to an unpredictable temporary file in the same folder and renamed
  into place (:func:`write_text_atomic`, :func:`atomic_path`): a reader never sees half a
  file, and a link at the output path is *replaced*, its target left alone.
* An existing file (or link, dangling or not) is replaced only when asked (``overwrite``),
  and keeps its permission bits.
* :func:`exclusive_lock` lets one process at a time write an output (a sweep's table): a
  second writer is refused at once; the lock is the kernel's (``flock``), so a killed run
  leaves no lock held (its lock file stays, unlocked: the next run takes it), and a
  finished run removes its lock file.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from mountopt.errors import Keyword, OutputExistsError

__all__ = [
    "OutputLockedError",
    "atomic_path",
    "exclusive_lock",
    "file_path",
    "open_append",
    "write_text_atomic",
]


#: Opens of a lock file that another process removes in between, before giving up.
_LOCK_ATTEMPTS = 100


def _names(path: Path, fd: int) -> bool:
    """Whether ``path`` (not followed) is the file open as ``fd``."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return False
    own = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (own.st_dev, own.st_ino)


class OutputLockedError(OutputExistsError):
    """Another process is writing this output."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _check_target(path: Path, overwrite: bool) -> int:
    """Refuse what may not be replaced; the permission bits the new file gets."""
    if os.path.lexists(path):
        st = os.lstat(path)
        if stat.S_ISDIR(st.st_mode):  # never replaced, --force or not
            raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(path))
        if not overwrite:
            kind = "is a link" if stat.S_ISLNK(st.st_mode) else "exists"
            raise OutputExistsError(
                f"{path}: {kind}; pass ", Keyword("overwrite", "True"), " to replace it"
            )
        if stat.S_ISREG(st.st_mode):
            return stat.S_IMODE(st.st_mode)  # keep the mode of the file we replace
    return 0o666 & ~_umask()  # a new user file follows the umask (mkstemp makes 0600)


def file_path(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path; a name ending in a separator (``out/``) is a folder's, not a file's
    (Path would drop the slash and write a file ``out``)."""
    text = os.fspath(path)
    if text.endswith(("/", os.sep)):
        raise IsADirectoryError(errno.EISDIR, "names a folder (a trailing /), not a file", text)
    return Path(path)


def check_writable(path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Fail now, before a long run, if ``path`` could not be written at its end.

    Refuses an existing file (unless ``overwrite``) or a folder, and tries a temporary file
    in the folder (or its nearest existing parent), so permissions, read-only file systems
    and over-long names are found at once. OS errors name ``path``, not the probe.
    """
    path = file_path(path)
    try:
        _check_target(path, overwrite)
        folder = path.parent
        while not folder.exists() and folder != folder.parent:
            folder = folder.parent
        if not folder.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, "a parent is not a folder", str(folder))
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except FileExistsError:
        raise
    except OSError as exc:
        raise _named(exc, path) from None


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[Path]:
    """A temporary path (same folder, same suffix) to write; renamed to ``path`` on success.

    For writers that want a file name (matplotlib's ``savefig``, animation writers).
    """
    path = file_path(path)
    mode = _check_target(path, overwrite)
    folder = path.parent
    folder.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=path.suffix or ".tmp", dir=folder
        )
    except OSError as exc:
        raise _named(exc, path) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, mode)
        os.replace(tmp, path)  # rename replaces a link itself, never its target
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        # the user knows the output, not our temporary name; a full disk names no file
        if exc.filename in (None, tmp, str(tmp)):
            raise _named(exc, path) from None
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _named(exc: OSError, path: Path | str) -> OSError:
    """The same OS error, naming ``path`` (the output) instead of a temporary file (or of no
    file: a full disk's ENOSPC from a write names none)."""
    return type(exc)(exc.errno, exc.strerror or str(exc), str(path))


def named_errors(path: Path | str) -> Any:
    """A context in which an OS error that names no file (or a temporary one) names ``path``."""

    @contextlib.contextmanager
    def context() -> Iterator[None]:
        try:
            yield
        except OSError as exc:
            if exc.filename is None:
                raise _named(exc, path) from None
            raise

    return context()


def write_text_atomic(path: Path | str, text: str, *, overwrite: bool = False) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename (never half a file)."""
    with (
        atomic_path(path, overwrite=overwrite) as tmp,
        open(tmp, "w", encoding="utf-8", newline="\n") as fh,
    ):
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


def open_append(path: Path | str) -> Any:
    """Open an existing regular file for appending, refusing to follow a link."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0))
    return os.fdopen(fd, "a", encoding="utf-8", newline="")


@contextlib.contextmanager
def exclusive_lock(path: Path | str) -> Iterator[None]:
    """Hold ``PATH.lock`` while writing ``path``; refuse at once if another process holds it.

    The lock file is removed when the writer is done, while it still holds the lock, so no
    ``.lock`` file is left beside the table. A process that opened the file before it was
    removed may get the lock of that removed file after the writer closes it; so a lock counts
    only while the path still names the file locked (its inode), else it is opened again: of
    all processes holding a lock at one time, one holds the file the path names.
    """
    import fcntl

    lock = Path(f"{path}.lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
    for _attempt in range(_LOCK_ATTEMPTS):
        try:
            fd = os.open(lock, flags, 0o666 & ~_umask())
        except OSError as exc:  # name the output; its lock file is ours, not the user's
            raise type(exc)(
                exc.errno, f"{exc.strerror} (its lock file {lock.name})", str(path)
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise OutputLockedError(
                f"{path}: another mountopt process (pid {holder}) is writing it; wait for it "
                "to finish, or choose another ",
                Keyword("out", "..."),
            ) from None
        except BaseException:
            os.close(fd)
            raise
        if _names(lock, fd):
            break
        os.close(fd)  # the file was removed (or replaced) while we waited: try the new one
    else:
        raise OutputLockedError(f"{path}: its lock file {lock.name} keeps being replaced")
    try:
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
        except OSError as exc:  # a full disk: name the output, as above
            raise type(exc)(
                exc.errno, f"{exc.strerror} (its lock file {lock.name})", str(path)
            ) from None
        yield
    finally:
        if _names(lock, fd):  # still ours: remove it before the lock goes
            with contextlib.suppress(OSError):
                os.unlink(lock)
        os.close(fd)  # closing releases the lock; a killed process releases it too
