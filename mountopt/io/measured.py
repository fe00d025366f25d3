"""Measured modal data (a modal test) as a file: TOML, a CSV of frequencies, or UFF.

TOML, SI units (``[units] length = "mm"`` for the points, as in problem files)::

    name = "v6_diesel_table3"
    source = "Spiekermann, Radcliffe & Goodman 1985, Table 3"

    [[points]]                     # optional: where the shapes were measured
    name = "front_left"
    position = [0.30, -0.30, 0.20] # body coordinates, m

    [[modes]]
    frequency_hz = 4.17
    shape = [[0.1, -0.3, 0.0]]     # optional: [ux, uy, uz] at each point, any scale and sign
                                   # (or by name: shape = { front_left = [0.1, -0.3, 0.0] })
    damping_ratio = 0.04           # optional, kept for reference
    weight = 1.0                   # optional: 2 counts this mode's residual twice as much
    model_mode = 1                 # optional: the model mode (1-6) it is, if known; else
                                   # paired by MAC (with shapes) or by frequency

A CSV has a header with a ``frequency_hz`` column (or ``frequency``, with a unit as mount
tables have: ``frequency [Hz]``, ``frequency_hz [kHz]``) and optional ``weight``,
``damping_ratio``, ``mode``. A Universal File (``.uff``/``.unv``; ``pip install
"mountopt[uff]"``) gives nodes (dataset 15 or 2411, dataset 164 for its units) and normal
modes (dataset 55, analysis type 2: the frequency and the three translations at each node).

Unmeasured modes are allowed: a test that excites five of six modes has five ``[[modes]]``.
Every error is one line naming the file and the mode or point
(:class:`~mountopt.errors.MeasuredDataError`). Files are data: read with :mod:`tomllib` and
:mod:`csv`, never evaluated.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mountopt.errors import MeasuredDataError, ProblemFileError, did_you_mean

__all__ = [
    "MeasuredData",
    "MeasuredMode",
    "MeasuredPoint",
    "load_measured",
    "loads_measured",
    "read_measured_bytes",
    "save_uff",
    "shipped_measured",
]

TOP_KEYS = {"name", "title", "source", "note", "units", "points", "modes"}
POINT_KEYS = {"name", "position"}
MODE_KEYS = {"frequency_hz", "shape", "damping_ratio", "weight", "name", "model_mode"}
#: A CSV's columns and their unit kinds (:data:`CSV_KINDS`; ``None``: no unit).
CSV_COLUMNS: dict[str, str | None] = {
    "frequency_hz": "frequency",
    "weight": None,
    "damping_ratio": None,
    "mode": None,
    "model_mode": None,
}
CSV_ALIASES = {"frequency": "frequency_hz"}
CSV_KINDS = {"frequency": ("Hz", "a frequency, e.g. 'Hz' or 'kHz'")}
UNIT_KEYS = {"length"}
UFF_SUFFIXES = (".uff", ".unv")


@dataclass(frozen=True)
class MeasuredPoint:
    """A measurement point in body coordinates (m)."""

    name: str
    position: tuple[float, float, float]


@dataclass(frozen=True)
class MeasuredMode:
    """One measured mode: its frequency and, optionally, its shape at the points."""

    frequency_hz: float
    shape: np.ndarray | None = field(default=None, repr=False)  # (points, 3)
    damping_ratio: float | None = None
    weight: float = 1.0
    name: str = ""
    model_mode: int | None = None  # 1-6: the engineer's pairing, if stated


@dataclass(frozen=True, eq=False)
class MeasuredData:
    """The measured modes of a test, with the points their shapes refer to.

    Examples
    --------
    >>> data = loads_measured("[[modes]]\\nfrequency_hz = 4.17\\n")
    >>> data.frequencies_hz.tolist(), data.has_shapes
    ([4.17], False)
    """

    modes: tuple[MeasuredMode, ...]
    points: tuple[MeasuredPoint, ...] = ()
    name: str = "measured"
    title: str = ""
    source: str = ""
    path: str = "<measured>"

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def weights(self) -> np.ndarray:
        return np.array([m.weight for m in self.modes])

    @property
    def has_shapes(self) -> bool:
        return any(m.shape is not None for m in self.modes)

    @property
    def point_positions(self) -> np.ndarray:
        """``(points, 3)`` in m."""
        return np.array([p.position for p in self.points]).reshape(-1, 3)

    @property
    def labels(self) -> list[str]:
        """Each measured mode's name (default ``"1"``, ``"2"``, ... in file order)."""
        return [m.name or str(i + 1) for i, m in enumerate(self.modes)]

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "frequencies_hz": self.frequencies_hz.tolist(),
            "points": [{"name": p.name, "position": list(p.position)} for p in self.points],
            "shapes": [None if m.shape is None else m.shape.tolist() for m in self.modes],
        }


# --- finding a file ------------------------------------------------------------------------
def measured_dirs() -> list[Path]:
    """Folders of measured data: ``measured/`` in each problem folder (the user's first, then
    the shipped ``mountopt.problems.measured``)."""
    from mountopt.io.registry import problem_dirs

    return [d / "measured" for d in problem_dirs() if (d / "measured").is_dir()]


def shipped_measured() -> dict[str, Path]:
    """The shipped measured data sets, ``{name: path}`` (e.g. ``v6_diesel_table3``)."""
    found: dict[str, Path] = {}
    for d in measured_dirs():
        for p in sorted([*d.glob("*.toml"), *d.glob("*.csv")]):
            found.setdefault(p.stem, p)
    return dict(sorted(found.items()))


def _resolve(source: str | os.PathLike[str]) -> Path:
    if not isinstance(source, str | os.PathLike) or isinstance(source, bytes):
        from mountopt.errors import ArgumentTypeError

        raise ArgumentTypeError(
            f"load_measured: expected a path or a shipped data set's name, "
            f"got {type(source).__name__}"
        )
    path = Path(source)
    text = str(source)
    looks_like_name = path.suffix == "" and "/" not in text and os.sep not in text
    if looks_like_name and not path.is_file():
        shipped = shipped_measured()
        if text in shipped:
            return shipped[text]
        hint = did_you_mean(text, shipped) if shipped else ""
        raise MeasuredDataError(
            source, "", "no such file or shipped measured data" + hint.replace("valid", "shipped")
        )
    return path


def _read_bytes(path: Path) -> bytes:
    try:
        if path.is_dir():
            raise MeasuredDataError(path, "", "is a folder, not a measured-data file")
        return path.read_bytes()
    except OSError as exc:
        raise MeasuredDataError(path, "", exc.strerror or str(exc)) from None


def _text(path: Path, data: bytes) -> str:
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]  # spreadsheets write CSV with a byte-order mark
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MeasuredDataError(path, "", f"not a text file ({exc.reason})") from None


def load_measured(source: str | os.PathLike[str]) -> MeasuredData:
    """Read measured modes from a TOML, CSV or UFF file, or a shipped data set by name.

    Raises
    ------
    MeasuredDataError
        One line naming the file and the mode or point, and what is wrong.

    Examples
    --------
    >>> load_measured("v6_diesel_table3").frequencies_hz.tolist()
    [4.17, 5.66, 6.47, 8.76, 12.47]
    """
    path = _resolve(source)
    suffix = path.suffix.lower()
    if suffix in UFF_SUFFIXES:
        _read_bytes(path)  # a missing or unreadable file: the usual one line
        return _load_uff(path)
    text = _text(path, _read_bytes(path))
    if suffix == ".csv":
        return _loads_csv(text, path)
    return loads_measured(text, path)


# --- TOML ----------------------------------------------------------------------------------
class _Where:
    def __init__(self, path: object, text: str | None) -> None:
        self.path, self.text = path, text

    def error(self, key: str, message: str) -> MeasuredDataError:
        from mountopt.io.problem_file import _locate

        return MeasuredDataError(self.path, key, message, _locate(self.text, key))


def _finite(where: _Where, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise where.error(key, f"expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise where.error(key, f"must be finite, got {value!r}")
    return v


def _vector3(where: _Where, key: str, value: Any) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise where.error(key, f"expected [x, y, z], got {value!r}")
    x, y, z = (_finite(where, f"{key}[{i}]", v) for i, v in enumerate(value))
    return (x, y, z)


def _string(where: _Where, key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise where.error(key, f"expected a string, got {value!r}")
    return value


def _length_factor(where: _Where, data: Mapping[str, Any]) -> float:
    units = data.get("units")
    if units is None:
        return 1.0
    if not isinstance(units, Mapping):
        raise where.error("units", "expected a table ([units])")
    for k in units:
        if k not in UNIT_KEYS:
            raise where.error(f"units.{k}", "unknown key" + did_you_mean(k, UNIT_KEYS))
    if "length" not in units:
        return 1.0
    from mountopt.io.units import unit_factor

    text = _string(where, "units.length", units["length"])
    try:
        return unit_factor(text, "length")
    except ValueError as exc:
        raise where.error("units.length", str(exc)) from None


def _check_keys(where: _Where, prefix: str, table: Any, valid: set[str]) -> Mapping[str, Any]:
    if not isinstance(table, Mapping):
        raise where.error(prefix, "expected a table")
    for k in table:
        if k not in valid:
            raise where.error(
                f"{prefix}.{k}" if prefix else k, "unknown key" + did_you_mean(k, valid)
            )
    return table


def read_measured_bytes(data: bytes, filename: str) -> MeasuredData:
    """A TOML or CSV measured-data file from its bytes (an upload), by its suffix.

    Examples
    --------
    >>> read_measured_bytes(b"frequency_hz\\n4.2\\n5.7\\n", "test.csv").frequencies_hz.tolist()
    [4.2, 5.7]
    """
    path = Path(filename)
    text = _text(path, data)
    if path.suffix.lower() == ".csv":
        return _loads_csv(text, path)
    return loads_measured(text, path)


def _tables(where: _Where, data: Mapping[str, Any], name: str) -> list[Mapping[str, Any]]:
    raw = data.get(name, [])
    if not isinstance(raw, list):
        raise where.error(name, f"expected an array of tables ([[{name}]])")
    return raw


def loads_measured(text: str, path: object = "<string>") -> MeasuredData:
    """Parse measured-data TOML text (see :func:`load_measured`)."""
    import tomllib

    where = _Where(path, text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MeasuredDataError(path, "", f"not valid TOML: {exc}") from None
    _check_keys(where, "", data, TOP_KEYS)
    factor = _length_factor(where, data)
    points = []
    for i, table in enumerate(_tables(where, data, "points")):
        key = f"points[{i}]"
        _check_keys(where, key, table, POINT_KEYS)
        if "position" not in table:
            raise where.error(f"{key}.position", "missing key")
        name = _string(where, f"{key}.name", table.get("name", str(i + 1)))
        pos = _vector3(where, f"{key}.position", table["position"])
        points.append(MeasuredPoint(name, tuple(factor * v for v in pos)))  # type: ignore[arg-type]
    names = [p.name for p in points]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise where.error(f"points[{i}].name", f"duplicate point name {n!r}")
    modes = []
    for i, table in enumerate(_tables(where, data, "modes")):
        key = f"modes[{i}]"
        _check_keys(where, key, table, MODE_KEYS)
        if "frequency_hz" not in table:
            raise where.error(f"{key}.frequency_hz", "missing key")
        shape = None
        if "shape" in table:
            shape = _shape(where, f"{key}.shape", table["shape"], names)
        modes.append(
            MeasuredMode(
                frequency_hz=_frequency(where, f"{key}.frequency_hz", table["frequency_hz"]),
                shape=shape,
                damping_ratio=_optional_nonneg(where, f"{key}.damping_ratio", table),
                weight=_weight(where, f"{key}.weight", table.get("weight", 1.0)),
                name=_string(where, f"{key}.name", table.get("name", "")),
                model_mode=_model_mode(where, f"{key}.model_mode", table.get("model_mode")),
            )
        )
    meta = {k: _string(where, k, data[k]) for k in ("name", "title", "source") if k in data}
    meta.setdefault("name", Path(str(path)).stem if str(path) != "<string>" else "measured")
    return _checked(MeasuredData(tuple(modes), tuple(points), path=str(path), **meta), where)


def _frequency(where: _Where, key: str, value: Any) -> float:
    if isinstance(value, float) and math.isnan(value):
        raise where.error(key, "is NaN: a measured frequency is a positive number of Hz")
    f = _finite(where, key, value)
    if f <= 0:
        raise where.error(key, f"must be positive (Hz), got {f:g}")
    return f


def _weight(where: _Where, key: str, value: Any) -> float:
    w = _finite(where, key, value)
    if w <= 0:
        raise where.error(key, f"must be positive, got {w:g} (leave a mode out instead)")
    return w


def _optional_nonneg(where: _Where, key: str, table: Mapping[str, Any]) -> float | None:
    leaf = key.rsplit(".", 1)[1]
    if leaf not in table:
        return None
    v = _finite(where, key, table[leaf])
    if v < 0:
        raise where.error(key, f"must not be negative, got {v:g}")
    return v


def _shape(where: _Where, key: str, value: Any, points: list[str]) -> np.ndarray:
    """A mode shape: a list with one [ux, uy, uz] per point (in the order of [[points]]), or
    a table by point name (``{ front = [...], rear = [...] }``) naming every point."""
    if not points:
        raise where.error(key, "a shape needs [[points]]: none are given")
    if isinstance(value, Mapping):
        for name in value:
            if name not in points:
                raise where.error(
                    f"{key}.{name}", "no such point in [[points]]" + did_you_mean(name, points)
                )
        missing = [p for p in points if p not in value]
        if missing:
            raise where.error(key, f"no value at point {missing[0]!r}: every point needs one")
        value = [value[p] for p in points]
    n_points = len(points)
    if not isinstance(value, list) or len(value) != n_points:
        got = len(value) if isinstance(value, list) else type(value).__name__
        raise where.error(
            key,
            f"expected {n_points} [ux, uy, uz] (one per point, in the order of [[points]]), "
            f"got {got}",
        )
    rows = np.array([_vector3(where, f"{key}[{j}]", v) for j, v in enumerate(value)])
    if not np.any(rows):
        raise where.error(key, "is all zero: a mode shape must move some point")
    return rows


def _model_mode(where: _Where, key: str, value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 6:
        raise where.error(key, f"expected a model mode number 1-6, got {value!r}")
    return int(value)


def _checked(data: MeasuredData, where: _Where) -> MeasuredData:
    if not data.modes:
        raise where.error("modes", "no measured modes: at least one frequency is needed")
    if len(data.modes) > 6:
        raise where.error(
            f"modes[{len(data.modes) - 1}]",
            f"{len(data.modes)} measured modes: a rigid body has six",
        )
    stated = [m.model_mode for m in data.modes]
    for i, k in enumerate(stated):
        if k is not None and stated.index(k) != i:
            raise where.error(
                f"modes[{i}].model_mode", f"model mode {k} is also modes[{stated.index(k)}]'s"
            )
    return data


# --- CSV -----------------------------------------------------------------------------------
def _loads_csv(text: str, path: Path) -> MeasuredData:
    where = _Where(path, None)
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise where.error("", "empty: expected a header with frequency_hz and one row per mode")
    from mountopt.io.mount_table import read_header

    header: list[str] = []
    factor = 1.0  # of the frequencies' unit, Hz
    for written in (c.strip() for c in rows[0]):
        name, unit, f = read_header(
            path, written, CSV_COLUMNS, aliases=CSV_ALIASES, kinds=CSV_KINDS, seen=header,
            error=MeasuredDataError, line=1,
        )  # fmt: skip
        if name == "frequency_hz" and not unit and "hz" not in written.lower():
            # a bare "frequency" may be a test report's rad/s: its unit is asked for
            raise MeasuredDataError(
                path, written, "no unit: frequency [Hz] (or a column frequency_hz)", 1
            )
        header.append(name)
        factor = f if name == "frequency_hz" else factor
    if "frequency_hz" not in header:
        raise MeasuredDataError(path, "frequency_hz", "missing column (the header names it)", 1)
    modes = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise MeasuredDataError(
                path, f"modes[{line - 2}]", f"{len(row)} cells, the header has {len(header)}", line
            )
        cells = dict(zip(header, (c.strip() for c in row), strict=True))
        key = f"modes[{line - 2}]"

        def number(col: str, cells: dict[str, str] = cells, key: str = key, line: int = line):
            try:
                return float(cells[col])
            except ValueError:
                raise MeasuredDataError(
                    path, f"{key}.{col}", f"expected a number, got {cells[col]!r}", line
                ) from None

        try:
            f = _frequency(where, f"{key}.frequency_hz", number("frequency_hz") * factor)
            weight = _weight(where, f"{key}.weight", number("weight")) if "weight" in cells else 1.0
            damping = number("damping_ratio") if cells.get("damping_ratio") else None
            stated = cells.get("model_mode")
            model_mode = _model_mode(
                where, f"{key}.model_mode", _integer(number("model_mode")) if stated else None
            )
        except MeasuredDataError as exc:
            raise MeasuredDataError(path, exc.key, exc.message, line) from None
        modes.append(MeasuredMode(f, None, damping, weight, cells.get("mode", ""), model_mode))
    return _checked(MeasuredData(tuple(modes), (), path.stem, path=str(path)), where)


def _integer(v: float) -> int | float:
    return int(v) if float(v).is_integer() else v


# --- UFF -----------------------------------------------------------------------------------
def _load_uff(path: Path) -> MeasuredData:
    try:
        import pyuff
    except ImportError:
        from mountopt.errors import MissingDependencyError

        raise MissingDependencyError(
            f'{path}: Universal Files need pyuff: pip install "mountopt[uff]"'
        ) from None
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions on corrupt files
        raise MeasuredDataError(path, "", f"not a readable Universal File ({exc})") from None
    if isinstance(sets, dict):
        sets = [sets]
    length = 1.0
    nodes: dict[int, tuple[float, float, float]] = {}
    shapes: list[tuple[float, dict[int, np.ndarray], int]] = []
    for k, ds in enumerate(sets):
        kind = ds.get("type")
        if kind == 164:
            length = 1.0 / float(ds.get("length", 1.0))  # UFF: SI = file value / factor
        elif kind in (15, 2411):
            for n, x, y, z in zip(ds["node_nums"], ds["x"], ds["y"], ds["z"], strict=True):
                nodes[int(n)] = (float(x), float(y), float(z))
        elif kind == 55:
            key = f"dataset {k + 1} (type 55)"
            if int(ds.get("analysis_type", 2)) != 2:
                raise MeasuredDataError(
                    path,
                    key,
                    "only normal modes (analysis type 2) are read, "
                    f"got analysis type {ds.get('analysis_type')}",
                )
            freq = float(ds.get("freq", math.nan))
            r = np.column_stack([np.real(ds[f"r{i}"]) for i in (1, 2, 3)])
            shapes.append((freq, dict(zip((int(n) for n in ds["node_nums"]), r, strict=True)), k))
    if not shapes:
        raise MeasuredDataError(path, "", "no mode shapes (dataset 55) in this Universal File")
    used = sorted({n for _, s, _ in shapes for n in s})
    missing = [n for n in used if n not in nodes]
    if missing:
        raise MeasuredDataError(
            path, f"node {missing[0]}", "has a shape but no coordinates (dataset 15 or 2411)"
        )
    points = tuple(
        MeasuredPoint(str(n), tuple(length * v for v in nodes[n]))
        for n in used  # type: ignore[misc]
    )
    where = _Where(path, None)
    modes = []
    for i, (freq, values, k) in enumerate(sorted(shapes, key=lambda s: s[0])):
        key = f"modes[{i}] (dataset {k + 1})"
        f = _frequency(where, f"{key}.frequency_hz", freq)
        gaps = [n for n in used if n not in values]
        if gaps:
            raise MeasuredDataError(
                path, key, f"no value at node {gaps[0]}: every mode needs every node"
            )
        shape = np.array([values[n] for n in used])
        if not np.all(np.isfinite(shape)):
            raise MeasuredDataError(path, key, "the shape has a NaN or infinite value")
        modes.append(MeasuredMode(f, shape))
    return _checked(MeasuredData(tuple(modes), points, path.stem, path=str(path)), where)


def save_uff(data: MeasuredData, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write measured modes with shapes as a Universal File (datasets 15 and 55), atomically:
    for exchange with modal-test software (and the tests of the reader)."""
    import pyuff

    from mountopt.io.atomic import atomic_path

    if not data.has_shapes:
        raise ProblemFileError(path, "", "a Universal File needs mode shapes")
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.unlink()  # pyuff appends to an existing file
        _write_uff(pyuff, data, tmp)


def _write_uff(pyuff: Any, data: MeasuredData, path: Path) -> None:
    nums = list(range(1, len(data.points) + 1))
    uff = pyuff.UFF(str(path))
    xyz = data.point_positions
    sets = [
        pyuff.prepare_15(
            node_nums=nums, def_cs=[0] * len(nums), disp_cs=[0] * len(nums), color=[1] * len(nums),
            x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2],
        )
    ]  # fmt: skip
    for i, m in enumerate(data.modes):
        shape = np.zeros((len(nums), 3)) if m.shape is None else m.shape
        sets.append(
            pyuff.prepare_55(
                model_type=1, id1="mountopt", id2="NONE", id3="NONE", id4="NONE", id5="NONE",
                analysis_type=2, data_ch=2, spec_data_type=8, data_type=2, n_data_per_node=3,
                r1=shape[:, 0], r2=shape[:, 1], r3=shape[:, 2], node_nums=nums, load_case=1,
                mode_n=i + 1, modal_m=0, freq=m.frequency_hz, modal_damp_vis=0.0,
                modal_damp_his=0.0,
            )
        )  # fmt: skip
    uff.write_sets(sets, mode="add")
