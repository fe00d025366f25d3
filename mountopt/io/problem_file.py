"""Problem files: TOML in SI units (or the file's ``[units]``), angles in degrees.

Every key a problem file may hold, and how it is read, converted, commented and written, is
declared once, in :mod:`mountopt.io.schema`; the README's "Problem files" section shows them
all (``tests/test_readme.py`` checks it against the schema). This module reads the text,
reports what is wrong with it in one line (file, line, key, a suggestion) and writes files
atomically.

Files are parsed with :mod:`tomllib`; nothing a user supplies is evaluated or unpickled.
"""

from __future__ import annotations

import os
import re
import tomllib
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mountopt.errors import InvalidSystemError, PlausibilityWarning, ProblemFileError, did_you_mean
from mountopt.io import toml_writer
from mountopt.io.atomic import write_text_atomic
from mountopt.io.registry import find_problem, shipped_problems
from mountopt.io.schema import PROBLEM, Reference, Table, read_problem, write_problem
from mountopt.model.plausibility import plausibility_notes
from mountopt.model.restraint import check_conditioning, check_finite, check_restrained
from mountopt.model.system import MountSystem

__all__ = [
    "Reference",
    "dumps_problem",
    "load_problem",
    "loads_problem",
    "problem_reference",
    "save_problem",
    "system_from_dict",
    "system_to_dict",
]


class _Context:
    """Where we are in a file, for one-line error messages with a line number if we can, and
    the item a key is in by the name the tables use (``mounts[2]`` is mount 3)."""

    def __init__(self, path: object, text: str | None, data: Any = None) -> None:
        self.path = path
        self.text = text
        self.data = data

    def error(self, key: str, message: str) -> ProblemFileError:
        label = _item_label(key, self.data)
        return ProblemFileError(self.path, key, message, _locate(self.text, key), label)


#: The arrays of tables whose items have names, and what one item is called.
_NAMED_ITEMS = {"mounts": "mount", "excitations": "excitation", "load_cases": "load case"}


def _item_label(key: str, data: Any) -> str:
    """``mount 3`` for a key in ``mounts[2]`` (its name; a mount's default is its number)."""
    m = re.match(r"(\w+)\[(\d+)\](.*)", key or "")
    if not m or m.group(1) not in _NAMED_ITEMS or not isinstance(data, Mapping):
        return ""
    if m.group(3) == ".name":  # its own name is what is wrong: the message names it
        return ""
    items, i = data.get(m.group(1)), int(m.group(2))
    if not isinstance(items, list) or i >= len(items) or not isinstance(items[i], Mapping):
        return ""
    name = items[i].get("name")
    if not isinstance(name, str) or not name.strip():
        if m.group(1) != "mounts":
            return ""
        name = str(i + 1)
    return f"{_NAMED_ITEMS[m.group(1)]} {name}"


def _locate(text: str | None, key: str) -> int | None:
    """Best-effort line number of a dotted key such as ``mounts[2].stiffness[1]``."""
    if not text or not key:
        return None
    parts = re.findall(r"([A-Za-z_][\w-]*)(?:\[(\d+)\])?", key)
    if not parts:
        return None
    table, index = parts[0]
    leaf = parts[1][0] if len(parts) > 1 else None
    lines = text.splitlines()
    current, count, header_line = "", -1, None
    for n, raw in enumerate(lines, start=1):
        line = raw.split("#", 1)[0].strip()
        m = re.fullmatch(r"\[\[\s*([\w.-]+)\s*\]\]", line)
        if m:
            current = m.group(1)
            count = count + 1 if current == table else count
            if current == table and index and int(index) == count and leaf is None:
                return n
            if current == table and index and int(index) == count:
                header_line = n
            continue
        m = re.fullmatch(r"\[\s*([\w.-]+)\s*\]", line)
        if m:
            current = m.group(1)
            if current == table and leaf is None:
                return n
            continue
        if leaf is None:
            if current == "" and re.match(rf"{re.escape(table)}\s*=", line):
                return n
            continue
        in_table = current == table and (not index or int(index) == count)
        if in_table and re.match(rf"{re.escape(leaf)}\s*=", line):
            return n
    return header_line


def system_from_dict(
    data: Mapping[str, Any],
    path: object = "<problem>",
    text: str | None = None,
    *,
    schema: Table = PROBLEM,
) -> MountSystem:
    """Build a validated :class:`MountSystem` from parsed problem-file data.

    ``schema`` is :data:`mountopt.io.schema.PROBLEM`, or one with more keys
    (:meth:`~mountopt.io.schema.Table.extend`).

    Raises :class:`~mountopt.errors.ProblemFileError` naming ``path`` and the offending key.
    """
    ctx = _Context(path, text, data)
    if isinstance(data, Mapping) and "name" not in data and str(path) != "<problem>":
        data = {**data, "name": Path(str(path)).stem}
    try:
        system = read_problem(data, schema)
        # A system the mounts do not hold, or whose modes cannot be computed accurately, is
        # bad input: say which motion is free, or how ill-conditioned it is.
        check_finite(system)
        check_restrained(system)
        check_conditioning(system)
        check_finite_statics(system)
        check_excitation_loads(system)
    except InvalidSystemError as exc:
        raise ctx.error(exc.key, exc.message) from None
    return system


def check_excitation_loads(system: MountSystem) -> None:
    """Every excitation's load within :data:`~mountopt.model.forcing.MAX_LOAD` (naming the
    key that puts it beyond)."""
    from mountopt.model.forcing import MAX_LOAD

    for i, e in enumerate(system.excitations):
        key = e.load_key(system.body.cg)
        if key is not None:
            what = "its moment about the C.G." if key == "point" else f"its {key}"
            raise InvalidSystemError(
                f"excitations[{i}].{key}",
                f"{what} is above {MAX_LOAD:g} (N, N m), beyond any machine: check the "
                "magnitude (units?)",
            )


def check_finite_statics(system: MountSystem) -> None:
    """Every static load gives finite deflections and forces (else: the input's magnitude)."""
    import numpy as np

    names = ["gravity", *[c.name for c in system.load_cases]]
    keys = ["body.gravity", *[f"load_cases[{i}]" for i in range(len(system.load_cases))]]
    with np.errstate(all="ignore"):  # an overflow is reported below, as one line
        k = system.stiffness_matrix()
        loads = system.static_loads()
        for name, key in zip(names, keys, strict=True):
            x = np.linalg.solve(k, loads[name])
            forces = k @ x
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(forces))):
                raise InvalidSystemError(
                    key, f"the static deflection under {name!r} overflows: check its magnitude"
                )


def _read(source: str | os.PathLike[str]) -> tuple[Path, str]:
    """Resolve a path or a shipped problem's name and read its text."""
    if not isinstance(source, str | os.PathLike) or isinstance(source, bytes):
        from mountopt.errors import ArgumentTypeError

        raise ArgumentTypeError(
            f"load_problem: expected a path or a problem's name (str), got {type(source).__name__}"
        )
    path = Path(source)
    text_source = str(source)
    if not text_source.strip():
        raise ProblemFileError(source, "", "empty name: give a problem file or a shipped name")
    looks_like_name = path.suffix == "" and os.sep not in text_source and "/" not in text_source
    try:
        is_file = path.is_file()
        exists = os.path.lexists(path)
    except OSError as exc:  # a name too long, a folder we may not search
        raise ProblemFileError(path, "", exc.strerror or str(exc)) from None
    if exists and not is_file and path.is_symlink() and not path.exists():
        try:
            path.resolve(strict=True)
        except RuntimeError:
            raise ProblemFileError(path, "", "a symbolic link loop") from None
        except OSError:
            raise ProblemFileError(path, "", "a dangling symbolic link") from None
    if not is_file:
        # a folder (or nothing) of that name here: a named problem, if there is one
        named = find_problem(text_source) if looks_like_name else None
        if named is None and path.is_dir():
            raise ProblemFileError(path, "", "is a folder, not a problem file")
        if named is None:
            shipped = list(shipped_problems())
            hint = did_you_mean(path.stem, shipped) if shipped else ""
            raise ProblemFileError(
                source,
                "",
                "no such file or shipped problem"
                + hint.replace("valid choices", "shipped problems"),
            )
        path = named
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ProblemFileError(path, "", exc.strerror or str(exc)) from None
    return path, _text_of(data, path)


def _text_of(data: bytes, path: object) -> str:
    """A TOML file's bytes as text: UTF-8 without a byte-order mark (a one-line error)."""
    if data.startswith(b"\xef\xbb\xbf"):
        raise ProblemFileError(
            path, "", "starts with a byte-order mark (UTF-8 BOM): save it as UTF-8 without one"
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemFileError(path, "", f"not a text file ({exc.reason})") from None


def _parse(text: str, path: object) -> dict[str, Any]:
    if not isinstance(text, str):
        from mountopt.errors import ArgumentTypeError

        raise ArgumentTypeError(f"expected problem-file text (str), got {type(text).__name__}")
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise ProblemFileError(path, "", "not valid TOML: nested too deeply") from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", msg)
        line = int(m.group(1)) if m else None
        if m:
            msg = msg[: m.start()] + f" (column {m.group(2)})"
        raise ProblemFileError(path, "", f"not valid TOML: {msg}", line) from None


def load_problem(source: str | os.PathLike[str], *, schema: Table = PROBLEM) -> MountSystem:
    """Load a problem file by path, or a shipped/user problem by name.

    Parameters
    ----------
    source : str or path
        A path to a ``.toml`` file, or a name such as ``"v6_diesel"`` (see
        :func:`mountopt.io.registry.shipped_problems`).
    schema : Table
        The keys a file may hold (:data:`mountopt.io.schema.PROBLEM`, or one extended).

    Raises
    ------
    ProblemFileError
        One line naming the file, the key and what is wrong.

    Examples
    --------
    >>> load_problem("v6_diesel").body.mass
    276.7
    """
    path, text = _read(source)
    return warn_implausible(system_from_dict(_parse(text, path), path, text, schema=schema), path)


def loads_problem(text: str, path: object = "<string>", *, schema: Table = PROBLEM) -> MountSystem:
    """Parse problem-file text (see :func:`load_problem`)."""
    return warn_implausible(system_from_dict(_parse(text, path), path, text, schema=schema), path)


def warn_implausible(system: MountSystem, path: object) -> MountSystem:
    """Warn (:class:`~mountopt.errors.PlausibilityWarning`) of what looks like wrong units."""
    for note in plausibility_notes(system):
        warnings.warn(f"{path}: {note}", PlausibilityWarning, stacklevel=3)
    return system


def problem_reference(source: str | os.PathLike[str]) -> Reference | None:
    """The ``[reference]`` table (known answer) of a problem file, if it has one."""
    path, text = _read(source)
    data = _parse(text, path)
    if "reference" not in data:
        return None
    try:
        return PROBLEM.key("reference").read_value(data["reference"], "reference")
    except InvalidSystemError as exc:
        raise _Context(path, text).error(exc.key, exc.message) from None


def system_to_dict(system: MountSystem, *, schema: Table = PROBLEM) -> dict[str, Any]:
    """The problem-file data of a system (the inverse of :func:`system_from_dict`)."""
    return write_problem(system, schema)


def dumps_problem(system: MountSystem, header: str = "", *, schema: Table = PROBLEM) -> str:
    """Problem-file text of a system; reading it back gives an equal system.

    A system read from a file with a ``[units]`` table is written in those units (equal
    after reading back to 1e-12 relative: values are written to 12 significant digits).
    """
    lines = [f"# {h}" if h else "#" for h in header.splitlines()]
    comments = schema.comments(dict(system.units))
    text = toml_writer.dumps(system_to_dict(system, schema=schema), comments=comments)
    return ("\n".join(lines) + "\n\n" if lines else "") + text


def save_problem(
    system: MountSystem,
    path: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    header: str = "",
    schema: Table = PROBLEM,
) -> Path:
    """Write a system as a problem file, atomically; refuse to replace a file unless asked.

    Raises
    ------
    FileExistsError
        If ``path`` exists and ``overwrite`` is false.
    """
    path = Path(path)
    text = dumps_problem(system, header, schema=schema)
    write_text_atomic(path, text, overwrite=overwrite)
    return path
