"""Catalogue files: a supplier's parts as CSV, Excel or TOML, units in the header.

One row (or ``[[parts]]`` table) per part::

    part,   compression [N/mm], lateral [N/mm], fore_aft [N/mm], price [EUR], max_load [N]
    HM-220, 220,                60,             60,              18.40,       900

Required: ``part`` (its name; also ``name``) and the three rates (``compression``,
``lateral``, ``fore_aft``; also ``kc``, ``kl``, ``kf``). Optional: ``loss_factor``, ``price``
(a unit in its header is the currency, kept as a label) and ``max_load``, the rated static
load along compression (N, or a force unit: ``max_load [kN]``). A column without a unit is SI.
Lines starting with ``#`` are comments (a CSV's provenance). Excel needs the ``[excel]``
extra, as mount tables do (:mod:`mountopt.io.mount_table`, whose reader this shares).

A TOML catalogue has the same columns as keys of ``[[parts]]`` tables, with an optional
``name``, ``source``, ``currency`` and a ``[units]`` table (``stiffness``, ``force``)::

    name = "genset_parts"
    [units]
    stiffness = "N/mm"
    [[parts]]
    part = "HM-220"
    compression = 220.0
    lateral = 60.0
    fore_aft = 60.0
    price = 18.4

A part of a TOML catalogue may carry a force-deflection curve per axis, the same schema as
a problem file's mount curve (:mod:`mountopt.model.curves`: strictly increasing, through the
origin), in m and N or the catalogue's ``[units]`` (``length``, ``force``)::

    [[parts]]
    part = "HP-150"
    lateral = 40.0
    fore_aft = 40.0
    [parts.curve.compression]
    deflection = [-4.0, 0.0, 4.0, 8.0, 11.0]     # mm with length = "mm"
    force = [-600.0, 0.0, 600.0, 1800.0, 4000.0]

On a curve axis the rate may be left out: it is the curve's tangent rate at the origin (a
rate given there that differs is replaced, with a warning, as in a problem file). A CSV or
Excel catalogue has no curves: a ``curve`` column is refused, pointing to the TOML form (a
table cell is no place for two arrays, and one file per catalogue keeps a part's data
together).

A bad cell or key is one line naming the file, the row (or line) and the column (or key),
e.g. ``parts.csv:4: price [EUR]: expected a number, got 'n/a'``, or for a curve
``parts.toml:12: parts[2].curve.compression.force: must be strictly increasing ...``. Files
are data: read with csv and tomllib readers, never evaluated.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mountopt.errors import ArgumentTypeError, InvalidSystemError, ProblemFileError, did_you_mean
from mountopt.io.mount_table import read_frame, read_rows
from mountopt.io.registry import problem_dirs
from mountopt.io.units import UNIT_KEYS, unit_factors
from mountopt.model.catalogue import Catalogue, Part
from mountopt.model.system import MOUNT_AXES

__all__ = [
    "CATALOGUE_KINDS",
    "COLUMNS",
    "SUFFIXES",
    "find_catalogue",
    "read_catalogue",
    "shipped_catalogues",
]

#: The unit kinds a catalogue may use: a problem file's stiffness, forces (the rated load,
#: curves) and lengths (curves' deflections).
CATALOGUE_KINDS: dict[str, tuple[str, str]] = {
    "stiffness": UNIT_KEYS["stiffness"],
    "force": ("N", "a force, e.g. 'N' or 'kN'"),
    "length": UNIT_KEYS["length"],
}
#: Column (and TOML key) -> its unit kind, or None.
COLUMNS: dict[str, str | None] = {
    "part": None,
    "compression": "stiffness",
    "lateral": "stiffness",
    "fore_aft": "stiffness",
    "loss_factor": None,
    "price": None,
    "max_load": "force",
}
_ALIASES = {
    "name": "part",
    "kc": "compression",
    "kl": "lateral",
    "kf": "fore_aft",
    "fore/aft": "fore_aft",
}
_REQUIRED = ("part", *MOUNT_AXES)
#: The file types a catalogue may be.
SUFFIXES = (".csv", ".txt", ".xlsx", ".xlsm", ".toml")
_TOML_TOP = ("name", "source", "currency", "units", "parts")


#: The folder, beside the problems, of TOML catalogues (a TOML file among the problems is one).
CATALOGUE_DIR = "catalogues"


def shipped_catalogues() -> dict[str, Path]:
    """Catalogues shipped with mountopt or in ``MOUNTOPT_PROBLEM_PATH``, ``{name: path}``:
    CSV and Excel files among the problems, and TOML ones in their ``catalogues`` folder."""
    found: dict[str, Path] = {}
    for d in problem_dirs():
        for folder, suffixes in ((d, (".csv", ".xlsx")), (d / CATALOGUE_DIR, SUFFIXES)):
            for suffix in suffixes:
                for p in sorted(folder.glob(f"*{suffix}")):
                    found.setdefault(p.stem, p)
    return dict(sorted(found.items()))


def find_catalogue(name: str) -> Path | None:
    """The path of a shipped catalogue, or None."""
    return shipped_catalogues().get(name)


def _resolve(source: str | os.PathLike[str]) -> Path:
    if not isinstance(source, str | os.PathLike) or isinstance(source, bytes):
        raise ArgumentTypeError(
            f"read_catalogue: expected a path or a catalogue's name, got {type(source).__name__}"
        )
    path = Path(source)
    text = str(source)
    if not text.strip():
        raise ProblemFileError(source, "", "empty name: give a catalogue file or a shipped name")
    try:
        if path.is_file():
            return path
        is_dir = path.is_dir()
    except OSError as exc:
        raise ProblemFileError(path, "", exc.strerror or str(exc)) from None
    named = find_catalogue(text) if path.suffix == "" and "/" not in text else None
    if named is not None:
        return named
    if is_dir:
        raise ProblemFileError(path, "", "is a folder, not a catalogue file")
    shipped = list(shipped_catalogues())
    hint = did_you_mean(path.stem, shipped).replace("valid choices", "shipped catalogues")
    raise ProblemFileError(
        source, "", "no such file or shipped catalogue" + (hint if shipped else "")
    )


def read_catalogue(source: str | os.PathLike[str]) -> Catalogue:
    """A catalogue from a CSV, Excel or TOML file, or a shipped catalogue by name.

    Raises :class:`~mountopt.errors.ProblemFileError`: one line naming the file, the row or
    line, and the column or key.

    Examples
    --------
    >>> c = read_catalogue("genset_parts")
    >>> len(c), c.currency, c.parts[0].name
    (20, 'EUR', 'RM-01')
    """
    path = _resolve(source)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ProblemFileError(
            path, "", f"a catalogue is .csv, .xlsx or .toml, not {suffix or 'no suffix'}"
        )
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ProblemFileError(path, "", exc.strerror or str(exc)) from None
    if suffix == ".toml":
        return _from_toml(path, data)
    frame = read_frame(path, data, what="a catalogue")
    for header in frame.columns:
        if str(header).strip().lower().startswith("curve"):
            raise ProblemFileError(
                path,
                str(header),
                "a CSV or Excel catalogue has no curves: give parts with force-deflection "
                "curves in a TOML catalogue ([[parts]] with [parts.curve.compression] "
                "deflection = [...], force = [...])",
            )
    table = read_rows(
        path,
        frame,
        COLUMNS,
        required=_REQUIRED,
        aliases=_ALIASES,
        text=("part",),
        labels=("price",),
        kinds=CATALOGUE_KINDS,
        what="part",
    )
    parts = []
    for line, values in table.rows:
        try:
            parts.append(_part(values))
        except InvalidSystemError as exc:
            column = _field(exc.key)
            header = table.headers.get(column, column)
            raise ProblemFileError(path, header, exc.message, line) from None
    lines = [line for line, _ in table.rows]
    return _catalogue(
        path,
        tuple(parts),
        path.stem,
        str(path),
        table.labels.get("price", ""),
        where=lambda i: lines[i],
    )


def _field(key: str) -> str:
    """The column of a part's error key (``part.stiffness[1]`` is ``lateral``)."""
    name = key.rpartition(".")[2]
    field, _, index = name.partition("[")
    if field == "stiffness":
        return MOUNT_AXES[int(index.rstrip("]") or 0)]
    return field


def _part(values: Mapping[str, Any]) -> Part:
    fields: dict[str, Any] = {
        "name": values.get("part", ""),
        "stiffness": [values[a] for a in MOUNT_AXES],
    }
    for key in ("loss_factor", "price", "max_load", "curve"):
        if key in values:
            fields[key] = values[key]
    return Part(**fields)


def _catalogue(
    path: Path, parts: tuple[Part, ...], name: str, source: str, currency: str, where: Any
) -> Catalogue:
    try:
        return Catalogue(parts, name=name, source=source, currency=currency)
    except InvalidSystemError as exc:
        # the one catalogue-wide error: a name listed twice (the row of the second)
        index = exc.key.partition("[")[2].partition("]")[0]
        line = where(int(index)) if index else None
        raise ProblemFileError(path, "part", exc.message, line) from None


def _curve(value: Any, where: str, factors: Mapping[str, float], error: Any) -> dict[str, Any]:
    """A part's curves, read as a problem file's mount curves are (the same schema, units
    and validation: :data:`mountopt.io.schema.CURVES`)."""
    from mountopt.io.schema import CURVES

    try:
        return CURVES.read(CURVES.convert(value, factors), where)
    except InvalidSystemError as exc:
        raise error(exc.key, exc.message) from None


def _curve_rates(values: dict[str, Any], path: Path, where: str, error: Any) -> None:
    """On a curve axis the rate is the curve's at the origin: filled in where left out, and
    a given rate that differs is replaced with a warning (as a problem file's mount); one
    that is not a number, or negative, is refused."""
    curve = values.get("curve")
    if not curve:
        return
    from mountopt.io.schema import curve_rate

    for axis, c in curve.items():
        key = f"{where}.{axis}"
        try:
            values[axis] = curve_rate(f"{path}: {key}: the rate", c, values.get(axis), key)
        except InvalidSystemError as exc:
            raise error(key, exc.message) from None


def _from_toml(path: Path, data: bytes) -> Catalogue:
    from mountopt.io.problem_file import _locate, _parse, _text_of

    text = _text_of(data, path)
    doc = _parse(text, path)

    def error(key: str, message: str) -> ProblemFileError:
        return ProblemFileError(path, key, message, _locate(text, key))

    for key in doc:
        if key not in _TOML_TOP:
            raise error(key, "unknown key" + did_you_mean(key, _TOML_TOP))
    for key in ("name", "source", "currency"):
        if key in doc and not isinstance(doc[key], str):
            raise error(key, f"expected a string, got {doc[key]!r}")
    units = doc.get("units", {})
    if not isinstance(units, Mapping):
        raise error("units", "expected a table ([units])")
    for key in units:
        if key not in CATALOGUE_KINDS:
            raise error(f"units.{key}", "unknown key" + did_you_mean(key, CATALOGUE_KINDS))
    factors = unit_factors({k: v for k, v in units.items() if k != "force"}, error)
    if "force" in units:
        from mountopt.io.units import unit_factor

        force = units["force"]
        if not isinstance(force, str):
            raise error("units.force", "expected a unit string (a force, e.g. 'kN')")
        try:
            factors["force"] = unit_factor(force, "force", CATALOGUE_KINDS)
        except ValueError as exc:
            raise error("units.force", str(exc)) from None
    tables = doc.get("parts")
    if not isinstance(tables, list) or not tables:
        raise error("parts", "expected [[parts]] tables, one per part")
    parts = []
    for i, table in enumerate(tables):
        where = f"parts[{i}]"
        if not isinstance(table, Mapping):
            raise error(where, "expected a table ([[parts]])")
        values: dict[str, Any] = {}
        for key, value in table.items():
            if key == "curve":
                values["curve"] = _curve(value, f"{where}.curve", factors, error)
                continue
            name = _ALIASES.get(key, key)
            if name not in COLUMNS:
                raise error(f"{where}.{key}", "unknown key" + did_you_mean(key, COLUMNS))
            kind = COLUMNS[name]
            if kind is not None and isinstance(value, int | float) and not isinstance(value, bool):
                value = value * factors.get(kind, 1.0)
            values[name] = value
        _curve_rates(values, path, where, error)
        for key in _REQUIRED:
            if key not in values:
                missing = "missing key"
                if key in MOUNT_AXES and values.get("curve"):
                    missing += f" (or a curve, [{where}.curve.{key}])"
                raise error(f"{where}.{key}", missing)
        if not isinstance(values["part"], str):
            raise error(f"{where}.part", f"expected a string, got {values['part']!r}")
        values["part"] = values["part"].strip()  # as a CSV cell: "A " is part A
        try:
            parts.append(_part(values))
        except InvalidSystemError as exc:
            raise error(f"{where}.{_field(exc.key)}", exc.message) from None
    return _catalogue(
        path,
        tuple(parts),
        doc.get("name", path.stem),
        doc.get("source", str(path)),
        doc.get("currency", ""),
        where=lambda i: _locate(text, f"parts[{i}].part"),
    )
