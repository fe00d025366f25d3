"""The problem-file schema: every key of every table, spelled once.

A :class:`Key` says all a problem file needs to know about one key: how its value is read
into the model (``read``; by default as it is, and the model's dataclass validates it),
its unit kind for a ``[units]`` table (``unit``), the comment written after it
(``comment``), when it is written (``when``) and whether it is required (``required``). A
:class:`Table` is a sequence of keys and the class they build. Reading, writing, the unit
conversion and the README's schema test all walk :data:`PROBLEM`; nothing else spells a key.

A new key is one entry in the table it belongs to (plus, usually, the field of the model's
dataclass that holds it). To try keys without changing this module, :meth:`Table.extend`
returns a schema with more keys, which the problem-file functions take as ``schema=``
(``tests/test_schema.py`` adds a load case's ``acceleration_g`` so; a mount's ``fit``,
catalogue ``part`` and force-deflection ``curve`` were tried so and are keys now).

>>> PROBLEM.key("mounts.stiffness").unit
'stiffness'
>>> PROBLEM.comments({"length": "mm"})["mounts.position"]
'mm'
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from mountopt.errors import InvalidSystemError, did_you_mean
from mountopt.io.units import UNIT_KEYS, scale, unit_factors
from mountopt.model.assembly import angles_from_axes
from mountopt.model.curves import ForceDeflection
from mountopt.model.forcing import DynamicRates, Excitation, OperatingRange
from mountopt.model.system import LIMIT_KEYS, MOUNT_AXES, Body, LoadCase, Mount, MountSystem
from mountopt.model.validate import number, vector

__all__ = [
    "PROBLEM",
    "REFERENCE",
    "Key",
    "Reference",
    "Table",
    "curve_rate",
    "read_problem",
    "string",
    "write_problem",
]

#: When a key is written: always, or only when its value differs from the field's default.
WHEN = ("always", "set")


@dataclass(frozen=True)
class Key:
    """One key of a problem-file table.

    Parameters
    ----------
    name : str
        The key as the file spells it; also the field of the table's class it fills.
    comment : str
        The end-of-line comment written after it. With a ``unit``, it starts with the internal
        unit, up to the first ``:`` or ``,`` (``"N/m: compression, ..."``), and a file with
        ``[units]`` gets its own unit there (``"N/mm: compression, ..."``).
    unit : str, optional
        A kind of :data:`~mountopt.io.units.UNIT_KEYS` (``"length"``, ``"stiffness"``, ...):
        ``[units]`` converts the value (a number or nested lists of numbers) on reading and
        back on writing.
    required : bool or str
        A table without it is an error: ``"missing key"``, or this message.
    when : {"set", "always"} or callable
        Written always, only when it differs from the default of its field (``"set"``), or
        when ``when(value)`` is true.
    read : callable, optional
        ``read(key, value)``: the file's value as the field takes it, raising
        :class:`~mountopt.errors.InvalidSystemError` naming ``key`` (the dotted key in the
        file, ``mounts[2].part``). Without it the value goes to the class as it is.
    write : callable, optional
        The field's value as the file spells it (default: tuples as lists).
    table : Table, optional
        The value is a table of these keys (an inline table or a ``[section]``).
    array : bool
        With ``table``: an array of such tables (``[[mounts]]``).
    field : bool
        False for a key that is no field of the class: its table's ``prepare`` reads it,
        and it is never written (``compression_axis`` becomes ``orientation``).

    Examples
    --------
    >>> Key("position", comment="m", unit="length", required=True).unit
    'length'
    """

    name: str
    comment: str = ""
    unit: str | None = None
    required: bool | str = False
    when: str | Callable[[Any], bool] = "set"
    read: Callable[[str, Any], Any] | None = None
    write: Callable[[Any], Any] | None = None
    table: Table | None = None
    array: bool = False
    field: bool = True

    def __post_init__(self) -> None:
        if self.unit is not None and self.unit not in UNIT_KEYS:
            raise ValueError(
                f"{self.name}: unit kind {self.unit!r}" + did_you_mean(self.unit, UNIT_KEYS)
            )
        if not callable(self.when) and self.when not in WHEN:
            raise ValueError(f"{self.name}: when must be one of {WHEN} or a callable")
        if self.array and self.table is None:
            raise ValueError(f"{self.name}: an array of tables needs its table")

    def read_value(self, value: Any, where: str) -> Any:
        """The file's ``value`` at ``where`` as its field takes it."""
        if self.table is not None and self.array:
            if not isinstance(value, list):
                raise InvalidSystemError(where, f"expected an array of tables ([[{where}]])")
            return tuple(self.table.read(v, f"{where}[{i}]", i) for i, v in enumerate(value))
        if self.table is not None:
            return self.table.read(value, where)
        return value if self.read is None else self.read(where, value)

    def write_value(self, value: Any) -> Any:
        """A field's ``value`` as the file spells it."""
        if self.write is not None:
            return self.write(value)
        if self.table is not None and self.array:
            return [self.table.write(v) for v in value]
        if self.table is not None:
            return self.table.write(value)
        return _plain(value)

    def written(self, value: Any, default: Any) -> bool:
        if callable(self.when):
            return bool(self.when(value))
        return self.when == "always" or default is dataclasses.MISSING or value != default

    def commented(self, units: Mapping[str, str]) -> str:
        """The comment, with the file's unit in place of the internal one."""
        if self.unit not in units:
            return self.comment
        cut = [i for i in (self.comment.find(":"), self.comment.find(",")) if i >= 0]
        return units[self.unit] + self.comment[min(cut, default=len(self.comment)) :]


@dataclass(frozen=True)
class Table:
    """The keys of one problem-file table and the class they build.

    Parameters
    ----------
    keys : tuple of Key
        In the order they are written (and checked).
    build : callable
        Called with the fields (the keys present, after ``read`` and ``prepare``); a class
        whose ``__post_init__`` validates them. Default :class:`dict`.
    prefix : str
        The key ``build`` names in its :class:`~mountopt.errors.InvalidSystemError`
        (``"mount"`` in ``mount.stiffness``), replaced by where the table is in the file.
    prepare : callable, optional
        ``prepare(fields, where, index)`` before ``build``: fields from keys that are no field
        (``field=False``), defaults from the index in an array of tables.
    shape : str
        The message for a value that is not a table (default: ``expected a table ([key])``).

    Examples
    --------
    >>> PROBLEM.table("mounts.dynamic").names
    ('frequency_hz', 'stiffness', 'loss_factor')
    """

    keys: tuple[Key, ...]
    build: Callable[..., Any] = dict
    prefix: str = ""
    prepare: Callable[[dict[str, Any], str, int | None], None] | None = None
    shape: str = ""

    def __post_init__(self) -> None:
        names = self.names
        if len(set(names)) != len(names):
            raise ValueError(f"a key is given twice: {names}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(k.name for k in self.keys)

    def key(self, path: str) -> Key:
        """The key at a dotted ``path`` (``"mounts.dynamic.stiffness"``)."""
        head, _, rest = path.partition(".")
        for key in self.keys:
            if key.name == head:
                if not rest:
                    return key
                if key.table is None:
                    raise KeyError(f"{head!r} is not a table")
                return key.table.key(rest)
        raise KeyError(f"no key {head!r}" + did_you_mean(head, self.names))

    def table(self, path: str) -> Table:
        """The table at a dotted ``path``, ``""`` for this one."""
        if not path:
            return self
        table = self.key(path).table
        if table is None:
            raise KeyError(f"{path!r} is not a table")
        return table

    def walk(self, prefix: str = "") -> Iterator[tuple[str, Key]]:
        """Every ``(dotted path, key)``, nested tables included (``mounts.limits.x``)."""
        for key in self.keys:
            path = f"{prefix}.{key.name}" if prefix else key.name
            yield path, key
            if key.table is not None:
                yield from key.table.walk(path)

    def extend(
        self,
        path: str,
        *keys: Key,
        build: Callable[..., Any] | None = None,
        after: str | None = None,
        replace: bool = False,
    ) -> Table:
        """A copy with ``keys`` added to the table at ``path`` (``""``: this one).

        ``build`` replaces that table's class (one with fields for the new keys);
        ``after`` names the key they follow (default: at the end); ``replace`` lets a key
        take the place of one of the same name.

        Examples
        --------
        >>> s = PROBLEM.extend("load_cases", Key("note", read=string), after="name")
        >>> s.table("load_cases").names
        ('name', 'note', 'force', 'moment', 'gravity', 'acceleration_g')
        """
        if path:
            head, _, rest = path.partition(".")
            key = self.key(head)
            if key.table is None:
                raise KeyError(f"{head!r} is not a table")
            new = dataclasses.replace(
                key, table=key.table.extend(rest, *keys, build=build, after=after, replace=replace)
            )
            return dataclasses.replace(self, keys=tuple(new if k is key else k for k in self.keys))
        old = list(self.keys)
        for key in keys:
            if key.name in self.names and not replace:
                raise ValueError(f"{key.name!r} is a key already (replace=True replaces it)")
        if replace:
            given = {k.name: k for k in keys}
            old = [given.pop(k.name, k) for k in old]
            keys = tuple(given.values())
        at = len(old) if after is None else [k.name for k in old].index(after) + 1
        return dataclasses.replace(
            self, keys=(*old[:at], *keys, *old[at:]), build=build or self.build
        )

    # --- reading ---------------------------------------------------------------------------
    def read(self, data: Any, where: str = "", index: int | None = None) -> Any:
        """The object this table's file data builds; InvalidSystemError naming the file's key.

        Examples
        --------
        >>> PROBLEM.table("operating").read({"rpm": [600, 750]}, "operating")
        OperatingRange(rpm=(600.0, 750.0), frequency_hz=None)
        >>> PROBLEM.table("operating").read({"rmp": [600, 750]}, "operating")
        Traceback (most recent call last):
        ...
        mountopt.errors.InvalidSystemError: operating.rmp: unknown key; did you mean 'rpm'?
        """
        if not isinstance(data, Mapping):
            shape = self.shape or f"expected a table ([{where}]), got {type(data).__name__}"
            raise InvalidSystemError(where, shape)
        names = self.names
        for name in data:
            if name not in names:
                raise InvalidSystemError(
                    _join(where, name), "unknown key" + did_you_mean(name, names)
                )
        for key in self.keys:
            if key.required and key.name not in data:
                missing = key.required if isinstance(key.required, str) else "missing key"
                raise InvalidSystemError(_join(where, key.name), missing)
        fields = {
            k.name: k.read_value(data[k.name], _join(where, k.name))
            for k in self.keys
            if k.name in data
        }
        if self.prepare is not None:
            self.prepare(fields, where, index)
        args = {k.name: fields[k.name] for k in self.keys if k.field and k.name in fields}
        try:
            return self.build(**args)
        except InvalidSystemError as exc:
            key = exc.key
            if self.prefix and (
                key == self.prefix or key.startswith((f"{self.prefix}.", f"{self.prefix}["))
            ):
                key = where + key[len(self.prefix) :]
            raise InvalidSystemError(key, exc.message) from None

    # --- writing ---------------------------------------------------------------------------
    def write(self, obj: Any) -> dict[str, Any]:
        """The file data of an object this table builds (the inverse of :meth:`read`)."""
        if isinstance(obj, Mapping):  # a table of free keys: as given, in its order
            by_name = {k.name: k for k in self.keys}
            return {
                n: by_name[n].write_value(v) if n in by_name else _plain(v) for n, v in obj.items()
            }
        defaults = _defaults(type(obj))
        out = {}
        for key in self.keys:
            if key.field:
                value = getattr(obj, key.name)
                if key.written(value, defaults.get(key.name, dataclasses.MISSING)):
                    out[key.name] = key.write_value(value)
        return out

    def comments(self, units: Mapping[str, str] | None = None) -> dict[str, str]:
        """End-of-line comments by dotted key (``mounts.position``), in the file's ``units``."""
        return {p: k.commented(units or {}) for p, k in self.walk() if k.comment}

    # --- units -----------------------------------------------------------------------------
    def convert(self, data: Any, factors: Mapping[str, float], inverse: bool = False) -> Any:
        """File data with every value of a kind in ``factors`` in internal units (or back).

        ``factors`` gives how many internal units one file unit is, per kind
        (:func:`~mountopt.io.units.unit_factors`); ``inverse`` converts internal values to the
        file's units, to 12 significant digits (for writing). What is not a table or a number
        is left as it is, for the validation after it to name.

        Examples
        --------
        >>> d = {"body": {"mass": 2.0, "cg": [0, 0, 100]}, "mounts": [{"position": [1, 2, 3]}]}
        >>> PROBLEM.convert(d, {"length": 0.001})["mounts"][0]["position"]
        [0.001, 0.002, 0.003]
        """
        if not factors or not isinstance(data, Mapping):
            return data
        out = dict(data)
        for key in self.keys:
            if key.name not in out:
                continue
            value = out[key.name]
            if key.table is not None and key.array:
                if isinstance(value, list):
                    out[key.name] = [key.table.convert(v, factors, inverse) for v in value]
            elif key.table is not None:
                out[key.name] = key.table.convert(value, factors, inverse)
            elif key.unit in factors:
                factor = factors[key.unit]
                factor = 1.0 / factor if inverse else factor
                out[key.name] = scale(value, factor, 12 if inverse else None)
        return out

    def unit_keys(self) -> dict[str, list[str]]:
        """The dotted keys each ``[units]`` kind converts.

        Examples
        --------
        >>> PROBLEM.unit_keys()["damping"]
        ['mounts.damping']
        """
        out: dict[str, list[str]] = {kind: [] for kind in UNIT_KEYS}
        for path, key in self.walk():
            if key.unit is not None:
                out[key.unit].append(path)
        return out


def _join(where: str, name: str) -> str:
    return f"{where}.{name}" if where else name


def _plain(value: Any) -> Any:
    """Tuples as lists, nested; mappings as dicts (what the TOML writer takes)."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


@functools.cache
def _defaults(cls: type) -> dict[str, Any]:
    if not dataclasses.is_dataclass(cls):
        return {}
    out = {}
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            out[f.name] = f.default
        elif f.default_factory is not dataclasses.MISSING:
            out[f.name] = f.default_factory()
    return out


# --- readers -----------------------------------------------------------------------------------
def string(key: str, value: Any) -> str:
    """A string, else InvalidSystemError naming ``key``.

    Examples
    --------
    >>> string("title", 3)
    Traceback (most recent call last):
    ...
    mountopt.errors.InvalidSystemError: title: expected a string, got 3
    """
    if not isinstance(value, str):
        raise InvalidSystemError(key, f"expected a string, got {value!r}")
    return value


def _positive(key: str, value: Any) -> float:
    v = number(key, value)
    if v <= 0:
        raise InvalidSystemError(key, "must be positive")
    return v


def _mode_shapes(key: str, rows: Any) -> tuple[tuple[float, ...], ...]:
    if not isinstance(rows, list) or len(rows) != 6:
        raise InvalidSystemError(key, "expected 6 rows of 6 numbers")
    return tuple(vector(f"{key}[{i}]", r, 6) for i, r in enumerate(rows))


def _units(key: str, value: Any) -> tuple[tuple[str, str], ...]:
    """The ``[units]`` table as the system keeps it ((kind, unit) pairs); checked on reading."""
    if not isinstance(value, Mapping):
        raise InvalidSystemError(key, f"expected a table ([{key}]), got {type(value).__name__}")
    return tuple(value.items())


def _mount_fields(fields: dict[str, Any], where: str, index: int | None) -> None:
    """A mount's name defaults to its number; ``compression_axis`` (and ``lateral_axis``)
    in place of ``orientation`` become the angles; a ``curve`` gives its axes' rates."""
    fields.setdefault("name", str((index or 0) + 1))
    _curve_rates(fields, where)
    if "lateral_axis" in fields and "compression_axis" not in fields:
        raise InvalidSystemError(f"{where}.lateral_axis", "needs compression_axis as well")
    if "compression_axis" not in fields:
        return
    if "orientation" in fields:
        raise InvalidSystemError(
            f"{where}.compression_axis", "give orientation or compression_axis, not both"
        )
    axes = [fields[k] for k in ("compression_axis", "lateral_axis") if k in fields]
    try:
        fields["orientation"] = angles_from_axes(*axes).tolist()
    except ValueError as exc:
        which = "lateral_axis" if "lateral" in str(exc) else "compression_axis"
        raise InvalidSystemError(f"{where}.{which}", str(exc)) from None


def _curve_rates(fields: dict[str, Any], where: str) -> None:
    """On an axis with a ``curve``, ``stiffness`` is the curve's rate at the origin: the
    file's curve is taken as it is written, whatever number ``stiffness`` gives there (a
    warning says so when it differs). ``stiffness`` may be left out when every axis has a
    curve."""
    curve = fields.get("curve")
    if not isinstance(curve, dict) or not all(
        isinstance(c, ForceDeflection) for c in curve.values()
    ):
        if "stiffness" not in fields:
            raise InvalidSystemError(f"{where}.stiffness", "missing key")
        return  # not curves: the mount's validation names what is wrong
    if "stiffness" not in fields:
        missing = [a for a in MOUNT_AXES if a not in curve]
        if missing:
            raise InvalidSystemError(
                f"{where}.stiffness",
                f"missing key: the rates of {', '.join(missing)}, which have no curve",
            )
        fields["stiffness"] = [curve[a].origin_rate for a in MOUNT_AXES]
        return
    rates = fields["stiffness"]
    if not isinstance(rates, list | tuple) or len(rates) != 3:
        return  # the mount's validation names it
    rates = list(rates)
    for i, axis in enumerate(MOUNT_AXES):
        if axis not in curve:
            continue
        label = f"{where}.stiffness: the {axis} rate"
        rates[i] = curve_rate(label, curve[axis], rates[i], f"{where}.stiffness[{i}]")
    fields["stiffness"] = rates


def curve_rate(label: str, curve: ForceDeflection, given: Any, key: str) -> float:
    """The rate of a curve axis: the curve's tangent at the origin, whatever number ``given``
    says (a :class:`~mountopt.errors.PlausibilityWarning` starting with ``label`` where it
    differs; problem-file mounts and catalogue parts alike). A ``given`` that is not a finite,
    non-negative number is refused (:class:`~mountopt.errors.InvalidSystemError` naming
    ``key``), as on an axis without a curve: a typo is not a rate the curve replaces.

    Examples
    --------
    >>> curve_rate("x", ForceDeflection((0.0, 0.01), (0.0, 2000.0)), None, "stiffness[0]")
    200000.0
    """
    k = curve.origin_rate
    if given is None:
        return k
    given = number(key, given)  # a number, finite
    if given < 0:
        raise InvalidSystemError(
            key, f"must not be negative, got {given:g} N/m (on a curve axis it may be left out)"
        )
    if not math.isclose(given, k, rel_tol=1e-6):
        import warnings

        from mountopt.errors import PlausibilityWarning

        warnings.warn(
            f"{label} is its curve's, {k:,.6g} N/m at the origin, not the {given:,.6g} N/m "
            "given (the curve replaces it)",
            PlausibilityWarning,
            stacklevel=3,
        )
    return k


@dataclass(frozen=True)
class Reference:
    """A problem's known answer, shipped with it (pymoo style) and tested against it."""

    frequencies_hz: tuple[float, ...] | None = None
    frequency_tolerance_hz: float = 0.01
    mode_shapes: tuple[tuple[float, ...], ...] | None = None
    mode_shape_tolerance: float = 0.005
    note: str = ""


# --- the tables --------------------------------------------------------------------------------
BODY = Table(
    (
        Key("mass", "kg", unit="mass", required=True),
        Key(
            "inertia",
            "kg m^2, about the C.G.; the tensor: J_xy = -integral of x y dm",
            unit="inertia",
            required=True,
        ),
        Key("cg", "m", unit="length", when="always"),
        Key("gravity", "m/s^2, body axes", when="always"),
        Key("dimensions", "m, for drawing", unit="length"),
        Key("crank_axis", "crankshaft axis, body axes"),
        Key("inertia_check"),
    ),
    build=Body,
    prefix="body",
)

DYNAMIC = Table(
    (
        Key("frequency_hz", required=True),
        Key("stiffness", unit="stiffness", required=True),
        Key("loss_factor"),
    ),
    build=DynamicRates,
    prefix="dynamic",
)

#: A mount's packaging box: positions, rates and angles, each ``[lo, hi]``.
LIMITS = Table(
    tuple(
        Key(k, unit="stiffness" if k in MOUNT_AXES else "angle" if k[:6] == "theta_" else "length")
        for k in LIMIT_KEYS
    ),
    shape="expected a table such as { x = [lo, hi], theta_z = [lo, hi] }",
)

#: A force-deflection table along one mount axis (:class:`ForceDeflection`).
FORCE_DEFLECTION = Table(
    (
        Key("deflection", "m along the mount's axis, through 0", unit="length", required=True),
        Key("force", "N, the mount's force along it, 0 at 0", unit="force", required=True),
    ),
    build=ForceDeflection,
    prefix="curve",
)

#: A mount's curves, by axis.
CURVES = Table(
    tuple(Key(axis, table=FORCE_DEFLECTION) for axis in MOUNT_AXES),
    shape="expected a table of axes such as { compression = { deflection = [...], "
    "force = [...] } }",
)

MOUNT = Table(
    (
        Key("name"),
        Key("part", "catalogue part name", read=string),
        Key("position", "m", unit="length", required=True),
        Key("stiffness", "N/m: compression, lateral, fore/aft", unit="stiffness"),
        Key("orientation", "deg: about body X, then Y, then Z", unit="angle", when="always"),
        Key("compression_axis", read=vector, field=False),
        Key("lateral_axis", read=vector, field=False),
        Key("loss_factor", "structural damping: k (1 + i eta)"),
        Key("damping", "N s/m, viscous, along the mount's axes", unit="damping"),
        Key("support_stiffness", "N/m, in series with the mount", unit="stiffness"),
        Key("limits", table=LIMITS, when=bool),
        Key("dynamic", table=DYNAMIC),
        Key("fit", "rates to identify from measurements"),  # model updating (mountopt update)
        Key("curve", table=CURVES),
    ),
    build=Mount,
    prefix="mount",
    prepare=_mount_fields,
)

LOAD_CASE = Table(
    (
        Key("name", required=True),
        Key("force", "N at the C.G.", unit="force", when="always"),
        Key("moment", "N m", when="always"),
        Key("gravity", when="always"),
        Key("acceleration_g", "g, body axes: a steady acceleration, the mounts carry -m a"),
    ),
    build=LoadCase,
    prefix="load_case",
)

EXCITATION = Table(
    (
        Key("name", required=True),
        Key("force", "N", unit="force", when="always"),
        Key("moment", "N m", when="always"),
        Key("point", "m, where the force acts", unit="length"),
        Key("phase_deg"),
        Key("order"),
        Key("frequency_hz"),
        Key("amplitude"),
        Key("reference_rpm"),
        Key("reference_hz"),
    ),
    build=Excitation,
    prefix="excitation",
)

OPERATING = Table(
    (Key("rpm", "rev/min"), Key("frequency_hz")), build=OperatingRange, prefix="operating"
)

#: The ``[reference]`` table: a known answer, read by ``problem_reference``.
REFERENCE = Table(
    (
        Key("frequencies_hz", read=functools.partial(vector, length=6)),
        Key("frequency_tolerance_hz", read=_positive),
        Key("mode_shapes", read=_mode_shapes),
        Key("mode_shape_tolerance", read=_positive),
        Key("note", read=string),
    ),
    build=Reference,
)

#: A whole problem file.
PROBLEM = Table(
    (
        Key("name", read=string, when="always"),
        Key("title", read=string),
        Key("source", read=string),
        Key("units", read=_units, write=dict),
        Key("body", table=BODY, required="missing key: the [body] table is required"),
        Key(
            "mounts",
            table=MOUNT,
            array=True,
            required="missing key: no [[mounts]]; at least one is needed",
        ),
        Key("load_cases", table=LOAD_CASE, array=True),
        Key("excitations", table=EXCITATION, array=True),
        Key("operating", table=OPERATING),
        Key("reference", table=REFERENCE, field=False),  # checked here, read by problem_reference
    ),
    build=MountSystem,
)


def read_problem(data: Any, schema: Table = PROBLEM) -> MountSystem:
    """The system of parsed problem-file data: ``[units]`` converted, every key checked.

    Raises :class:`~mountopt.errors.InvalidSystemError` naming the file's key.
    """
    if isinstance(data, Mapping) and "units" in data:  # converted once, here
        pairs = schema.key("units").read_value(data["units"], "units")
        data = schema.convert(data, unit_factors(dict(pairs), InvalidSystemError))
    return schema.read(data)


def write_problem(system: Any, schema: Table = PROBLEM) -> dict[str, Any]:
    """A system as file data, in its file's ``[units]`` (the inverse of :func:`read_problem`)."""
    data = schema.write(system)
    if "units" in data:
        data = schema.convert(data, unit_factors(data["units"], ValueError), inverse=True)
    return data
