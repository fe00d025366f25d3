"""Mount tables from CSV or Excel, as supplier sheets and CAD exports give them.

One row per mount; columns by name, in any order, with the unit in brackets::

    name, x [mm], y [mm], z [mm], compression [N/mm], lateral [N/mm], fore_aft [N/mm], theta_y [deg]
    1,    -225,   -309,   -199,   223.667,            44.733,         44.733,          -45

Required: ``x``, ``y``, ``z`` and the three rates (``compression``, ``lateral``,
``fore_aft``; also ``kc``, ``kl``, ``kf``). Optional: ``name``, ``theta_x``, ``theta_y``,
``theta_z`` (default 0) and ``loss_factor``. The angles turn the mount's axes from body X,
Y, Z as a problem file's ``orientation`` does: with all three 0 (a table without them) the
compression axis is body X, so a mount under a vertical load needs ``theta_y = -90``; a table
whose weight lands mostly across the compression axes gets a plausibility note saying so.
The angles stay optional: the problem file has the same default, and the note catches the
case where it matters. A column without a unit is SI (m, N/m) or degrees. Units are read
with pint, like a problem file's ``[units]``; where every column of a kind has the same unit,
a problem file written from the table keeps it.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mountopt.errors import (
    InvalidSystemError,
    MissingDependencyError,
    ProblemFileError,
    did_you_mean,
)
from mountopt.io.units import UNIT_KEYS, unit_factor
from mountopt.model.system import Mount

__all__ = [
    "COLUMNS",
    "TableRows",
    "read_frame",
    "read_header",
    "read_mount_table",
    "read_mount_table_bytes",
    "read_rows",
]

#: Column -> (unit kind, index in its vector); ``None`` for columns without a unit.
COLUMNS: dict[str, tuple[str, int] | None] = {
    "name": None,
    "x": ("length", 0),
    "y": ("length", 1),
    "z": ("length", 2),
    "compression": ("stiffness", 0),
    "lateral": ("stiffness", 1),
    "fore_aft": ("stiffness", 2),
    "theta_x": ("angle", 0),
    "theta_y": ("angle", 1),
    "theta_z": ("angle", 2),
    "loss_factor": None,
}
_ALIASES = {"kc": "compression", "kl": "lateral", "kf": "fore_aft", "fore/aft": "fore_aft"}
_REQUIRED = ("x", "y", "z", "compression", "lateral", "fore_aft")
_HEADER = re.compile(r"^\s*(?P<name>[^\[\]()]+?)\s*(?:[\[(]\s*(?P<unit>[^\[\]()]*?)\s*[\])])?\s*$")


def read_frame(path: Path, data: bytes | None = None, what: str = "a mount table") -> Any:
    """The table as a frame of strings; ``data`` (the file's bytes) is read from memory.

    ``what`` names the table in the error for a file that is no CSV or Excel table."""
    import pandas as pd

    suffix = path.suffix.lower()
    source: Any = path if data is None else io.BytesIO(data)
    try:
        if suffix in (".xlsx", ".xlsm"):
            try:
                import openpyxl  # noqa: F401
            except ImportError:
                raise MissingDependencyError(
                    f'{path}: Excel tables need openpyxl: pip install "mountopt[excel]"'
                ) from None
            return pd.read_excel(source, sheet_name=0, dtype=object, engine="openpyxl")
        if suffix in (".csv", ".txt"):
            raw = path.read_bytes() if data is None else data  # read once, for all three
            text = raw.decode("utf-8", "replace")
            _check_cell_counts(path, text)
            frame = pd.read_csv(io.BytesIO(raw), dtype=object, skipinitialspace=True, comment="#")
            frame.attrs["lines"] = _data_lines(text)
            return frame
    except (MissingDependencyError, OSError, ProblemFileError):
        raise
    except Exception as exc:  # pandas and openpyxl raise many kinds for a damaged file
        what = " ".join(str(exc).split())[:200]
        raise ProblemFileError(path, "", f"not a readable table ({what})") from None
    raise ProblemFileError(path, "", f"{what} is .csv or .xlsx, not {suffix or 'no suffix'}")


def _check_cell_counts(path: Path, text: str) -> None:
    """Every row of a CSV has as many cells as its header: pandas fills a short row with
    empty cells (a dropped last angle became 0 deg, a dropped ``max_load`` no limit) and
    refuses a long one in its own words. A comment (from a ``#`` to the end of the line, as
    pandas reads it) and a blank line are not rows; quoted cells may hold line breaks."""
    import csv

    reader = csv.reader(io.StringIO(_without_comments(text), newline=""), skipinitialspace=True)
    width = None
    try:
        for record in reader:
            if not any(c.strip() for c in record):
                continue
            if width is None:
                width = len(record)
            elif len(record) != width:
                raise ProblemFileError(
                    path,
                    "",
                    f"{len(record)} cells, the header has {width} (a missing or extra comma?)",
                    reader.line_num,
                )
    except csv.Error:
        return  # pandas names what it cannot parse


def _without_comments(text: str) -> str:
    """``text`` with every comment cut, from a ``#`` outside quotes to the end of its line
    (line breaks kept, so line numbers stay those of the file).

    Examples
    --------
    >>> _without_comments('"A#1", 2 # rev. 2, p. 4\\n# note\\nB, 3\\n')
    '"A#1", 2 \\n\\nB, 3\\n'
    """
    out = []
    quoted = comment = False
    for c in text:
        if comment:
            if c not in "\r\n":
                continue
            comment = False
        elif c == '"':
            quoted = not quoted
        elif c == "#" and not quoted:
            comment = True
            continue
        out.append(c)
    return "".join(out)


def _data_lines(text: str) -> list[int]:
    """The file line of each row of a CSV after its header (comments and blank lines are
    not rows), so that a message names the line an editor shows."""
    lines = [
        n for n, t in enumerate(text.splitlines(), start=1) if t.strip() and t.lstrip()[0] != "#"
    ]
    return lines[1:]


def read_mount_table(path: str | os.PathLike[str]) -> tuple[tuple[Mount, ...], dict[str, str]]:
    """The mounts of a CSV or Excel table, and the units it used (per kind, where uniform).

    Raises :class:`~mountopt.errors.ProblemFileError` naming the file, the row and the
    column of what is wrong.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "mounts.csv"
    >>> _ = p.write_text("name,x [mm],y [mm],z [mm],kc [N/mm],kl [N/mm],kf [N/mm]\\n"
    ...                  "A,100,0,-50,200,50,50\\n")
    >>> mounts, units = read_mount_table(p)
    >>> mounts[0].position, mounts[0].stiffness, units
    ((0.1, 0.0, -0.05), (200000.0, 50000.0, 50000.0), {'length': 'mm', 'stiffness': 'N/mm'})
    """
    path = Path(path)
    return _mounts(path, read_frame(path))


def read_mount_table_bytes(data: bytes, name: str) -> tuple[tuple[Mount, ...], dict[str, str]]:
    """:func:`read_mount_table` of a file's contents, read from memory (an upload).

    ``name`` is the file's name: its suffix says CSV or Excel, and messages name it.

    Examples
    --------
    >>> mounts, units = read_mount_table_bytes(
    ...     b"x [mm],y [mm],z [mm],kc [N/mm],kl [N/mm],kf [N/mm]\\n100,0,-50,200,50,50\\n",
    ...     "mounts.csv")
    >>> mounts[0].name, mounts[0].position
    ('1', (0.1, 0.0, -0.05))
    """
    path = Path(name)
    return _mounts(path, read_frame(path, data))


@dataclass(frozen=True)
class TableRows:
    """A table read by :func:`read_rows`: ``(line, values)`` per row in internal units (an
    empty cell of an optional column left out), the units each kind was given in, the
    labels of ``labels`` columns, and each column's header as written (for messages)."""

    rows: list[tuple[int, dict[str, Any]]]
    units: dict[str, set[str]]
    labels: dict[str, str]
    headers: dict[str, str]


def read_rows(
    path: Path,
    frame: Any,
    columns: Mapping[str, str | None],
    *,
    required: Sequence[str] = (),
    aliases: Mapping[str, str] | None = None,
    text: Sequence[str] = (),
    labels: Sequence[str] = (),
    kinds: Mapping[str, tuple[str, str]] = UNIT_KEYS,
    what: str = "mount",
) -> TableRows:
    """The rows of a table with units in its header, in internal units.

    ``columns`` maps each column's name to its unit kind (a key of ``kinds``) or None;
    ``text`` columns are read as strings, ``labels`` take a unit that is kept as a label
    (a currency), not converted. Returns the :class:`TableRows`. Raises
    :class:`~mountopt.errors.ProblemFileError` naming the file, the row and the
    column of what is wrong.
    """
    headers: dict[str, tuple[str, float]] = {}  # our name -> (header as written, factor)
    units: dict[str, set[str]] = {}
    labelled: dict[str, str] = {}
    for header in frame.columns:
        name, unit, factor = read_header(
            path, str(header), columns, aliases=aliases, kinds=kinds, labels=labels, seen=headers
        )
        kind = columns[name]
        if name in labels:
            if unit:
                labelled[name] = unit
        elif kind is not None:  # no unit: SI (or degrees)
            units.setdefault(kind, set()).add(unit or kinds[kind][0])
        headers[name] = (str(header), factor)
    missing = [c for c in required if c not in headers]
    if missing:
        raise ProblemFileError(path, "", f"missing columns {', '.join(missing)}")
    if frame.empty:
        raise ProblemFileError(path, "", f"no rows: one row per {what}")
    rows = []
    lines = frame.attrs.get("lines") or []
    for i, row in enumerate(frame.to_dict("records")):
        # the file's line (a CSV's comments are not rows); a spreadsheet's header is row 1
        line = lines[i] if i < len(lines) else i + 2
        values: dict[str, Any] = {}
        for name, (header, factor) in headers.items():
            cell = row[header]
            if name in text:
                values[name] = str(cell).strip() if cell == cell and cell is not None else ""
                continue
            try:
                number = float(cell)
            except (TypeError, ValueError):
                raise ProblemFileError(
                    path, header, f"expected a number, got {cell!r}", line
                ) from None
            if number != number:  # an empty cell
                if name in required:
                    raise ProblemFileError(path, header, "empty cell", line)
                continue
            values[name] = number * factor
        rows.append((line, values))
    return TableRows(rows, units, labelled, {k: h for k, (h, _) in headers.items()})


def read_header(
    path: Path,
    header: str,
    columns: Mapping[str, str | None],
    *,
    aliases: Mapping[str, str] | None = None,
    kinds: Mapping[str, tuple[str, str]] = UNIT_KEYS,
    labels: Sequence[str] = (),
    seen: Collection[str] = (),
    error: type[ProblemFileError] = ProblemFileError,
    line: int | None = None,
) -> tuple[str, str, float]:
    """One column's header, ``name [unit]`` (or ``name (unit)``): the column it is (by
    ``columns`` or ``aliases``, case and spaces aside), its unit as written and the factor
    to the internal unit of its kind (1 without a unit). ``error`` (at ``line``) names the
    file and the header: an unknown column, one of ``seen`` again, a unit of the wrong kind.

    Examples
    --------
    >>> read_header(Path("t.csv"), "Frequency [kHz]", {"frequency_hz": "frequency"},
    ...             aliases={"frequency": "frequency_hz"}, kinds={"frequency": ("Hz", "Hz")})
    ('frequency_hz', 'kHz', 1000.0)
    """
    aliases = aliases or {}
    m = _HEADER.match(header)
    raw = (m.group("name") if m else header).strip().lower().replace(" ", "_")
    name = aliases.get(raw, raw)
    if name not in columns:
        hint = did_you_mean(name, [*columns, *aliases])
        raise error(path, header, "unknown column" + hint, line)
    if name in seen:
        raise error(path, header, f"a second column for {name}", line)
    unit = (m.group("unit") or "").strip() if m else ""
    kind = columns[name]
    if not unit or name in labels:
        return name, unit, 1.0
    if kind is None:
        raise error(path, header, f"{name} takes no unit, got {unit!r}", line)
    try:
        return name, unit, unit_factor(unit, kind, kinds)
    except ValueError as exc:
        raise error(path, header, str(exc), line) from None


def _mounts(path: Path, frame: Any) -> tuple[tuple[Mount, ...], dict[str, str]]:
    kinds = {name: None if spec is None else spec[0] for name, spec in COLUMNS.items()}
    table = read_rows(path, frame, kinds, required=_REQUIRED, aliases=_ALIASES, text=("name",))
    units = table.units
    mounts = []
    for i, (line, values) in enumerate(table.rows):
        fields: dict[str, Any] = {
            "name": values.get("name") or str(i + 1),
            "position": [values["x"], values["y"], values["z"]],
            "stiffness": [values["compression"], values["lateral"], values["fore_aft"]],
            "orientation": [values.get(f"theta_{a}", 0.0) for a in "xyz"],
        }
        if "loss_factor" in values:
            fields["loss_factor"] = values["loss_factor"]
        try:
            mounts.append(Mount(**fields))
        except InvalidSystemError as exc:
            key = exc.key.removeprefix("mount").lstrip(".") or "row"
            raise ProblemFileError(path, key, exc.message, line) from None
    uniform = {k: next(iter(v)) for k, v in units.items() if len(v) == 1}
    # SI kinds need no [units] entry
    uniform = {k: u for k, u in uniform.items() if u != UNIT_KEYS[k][0]}
    return tuple(mounts), uniform
