"""One-line messages for errors the CLI reports (status 2, never a traceback)."""

from __future__ import annotations

__all__ = ["one_line", "os_error_line"]


def one_line(text: object) -> str:
    """``text`` with all whitespace runs (newlines too) as single spaces."""
    return " ".join(str(text).split())


def os_error_line(exc: OSError, path: object = None) -> str:
    """``path: what`` for an OS error (a file that cannot be read or written)."""
    if exc.strerror is None:  # raised with a message of ours (e.g. "exists; pass --force")
        return one_line(exc)
    where = exc.filename if exc.filename is not None else (path if path is not None else "")
    if exc.filename2 is not None:
        where = f"{where} -> {exc.filename2}"
    return one_line(f"{where}: {exc.strerror}" if where else exc.strerror)
