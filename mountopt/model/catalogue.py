"""A supplier's catalogue of mounts: parts with their rates, price and rated load (plain data).

A :class:`Part` is what a data sheet gives for one mount: its three principal rates
(compression, lateral, fore/aft, N/m, along the same local axes as a
:class:`~mountopt.model.system.Mount`), and optionally its loss factor, its price and its
rated static load along compression (N), and per axis an optional force-deflection curve
(:class:`~mountopt.model.curves.ForceDeflection`, as a problem file's mount has): on a curve
axis the part's rate is the curve's tangent rate at the origin, and a mount given the part
takes the part's curve. A :class:`Catalogue` is a list of parts with unique names. Choosing
parts for a system's mounts is :mod:`mountopt.optimize.catalogue`'s; reading a catalogue file
is :mod:`mountopt.io.catalogue`'s.

Examples
--------
>>> c = Catalogue((Part("A", (2e5, 5e4, 5e4), price=12.0), Part("B", (4e5, 1e5, 1e5))))
>>> c.names, c.rates[1].tolist(), c.has_prices
(('A', 'B'), [400000.0, 100000.0, 100000.0], False)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mountopt.errors import InvalidSystemError, did_you_mean
from mountopt.model.curves import ForceDeflection
from mountopt.model.system import MOUNT_AXES
from mountopt.model.validate import number as _number
from mountopt.model.validate import vector as _vector

__all__ = ["Catalogue", "Part", "synthetic_catalogue"]

Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class Part:
    """One catalogue part.

    Parameters
    ----------
    name : str
        The part's name (unique in its catalogue), as the supplier spells it.
    stiffness : 3-vector
        Rates in N/m along the local compression, lateral and fore/aft axes (as a mount's).
    loss_factor : float or 3-vector, optional
        Structural damping per axis (a chosen part brings it to its mount).
    price : float, optional
        Price per piece (any currency, the catalogue's; ``objective="price"`` needs one for
        every part).
    max_load : float, optional
        Rated static load along compression, N: the chosen part's mount must carry at most
        this under the weight.
    curve : mapping, optional
        Per axis (``compression``, ``lateral``, ``fore_aft``), the part's force-deflection
        curve. On such an axis ``stiffness`` is the curve's tangent rate at the origin (the
        value given there is replaced by it).

    Examples
    --------
    >>> c = ForceDeflection((-0.004, 0.0, 0.004, 0.008), (-600.0, 0.0, 600.0, 1800.0))
    >>> Part("HP-1", (1.0, 4e4, 4e4), curve={"compression": c}).stiffness[0]
    150000.0
    """

    name: str
    stiffness: Vector3
    loss_factor: Vector3 | None = None
    price: float | None = None
    max_load: float | None = None
    curve: Mapping[str, ForceDeflection] | None = field(default=None, hash=False)

    def __post_init__(self) -> None:
        key = "part"  # a file reader rewrites this to its row or key
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidSystemError(f"{key}.part", f"expected a non-empty name, got {self.name!r}")
        rates = _vector(f"{key}.stiffness", self.stiffness)
        curve = _checked_curve(f"{key}.curve", self.curve)
        if curve is not None:
            object.__setattr__(self, "curve", curve)
            rates = tuple(
                curve[a].origin_rate if a in curve else k
                for a, k in zip(MOUNT_AXES, rates, strict=True)
            )
        for axis, k in zip(MOUNT_AXES, rates, strict=True):
            if not k > 0 or not math.isfinite(k):
                raise InvalidSystemError(f"{key}.{axis}", f"must be a positive rate, got {k:g}")
        object.__setattr__(self, "stiffness", rates)
        eta = self.loss_factor
        if eta is not None:
            if isinstance(eta, int | float) and not isinstance(eta, bool):
                eta = (eta, eta, eta)
            eta = _vector(f"{key}.loss_factor", eta)
            if min(eta) < 0:
                raise InvalidSystemError(f"{key}.loss_factor", "must not be negative")
            object.__setattr__(self, "loss_factor", eta)
        for name in ("price", "max_load"):
            value = getattr(self, name)
            if value is None:
                continue
            v = _number(f"{key}.{name}", value)
            if not math.isfinite(v) or (v < 0 if name == "price" else v <= 0):
                what = "not negative" if name == "price" else "positive"
                raise InvalidSystemError(f"{key}.{name}", f"must be {what}, got {v:g}")
            object.__setattr__(self, name, v)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (``Part(**d)`` rebuilds it)."""
        out: dict[str, Any] = {"name": self.name, "stiffness": list(self.stiffness)}
        if self.loss_factor is not None:
            out["loss_factor"] = list(self.loss_factor)
        for name in ("price", "max_load"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        if self.curve is not None:
            out["curve"] = {
                a: {"deflection": list(c.deflection), "force": list(c.force)}
                for a, c in self.curve.items()
            }
        return out


def _checked_curve(key: str, curve: Mapping[str, Any] | None) -> dict[str, ForceDeflection] | None:
    """A part's curves by axis, in axis order (plain ``{deflection, force}`` data is built)."""
    if curve is None:
        return None
    if not isinstance(curve, Mapping) or not curve:
        raise InvalidSystemError(
            key, "expected a table of axes, e.g. { compression = { deflection = [...], ... } }"
        )
    for axis in curve:
        if axis not in MOUNT_AXES:
            raise InvalidSystemError(
                f"{key}.{axis}", "unknown axis" + did_you_mean(axis, MOUNT_AXES)
            )
    out = {}
    for axis in MOUNT_AXES:
        if axis not in curve:
            continue
        c = curve[axis]
        if isinstance(c, Mapping):
            try:
                c = ForceDeflection(**dict(c))
            except TypeError as exc:
                raise InvalidSystemError(f"{key}.{axis}", str(exc)) from None
            except InvalidSystemError as exc:
                raise InvalidSystemError(
                    f"{key}.{axis}" + exc.key[len("curve") :], exc.message
                ) from None
        if not isinstance(c, ForceDeflection):
            raise InvalidSystemError(f"{key}.{axis}", "expected a ForceDeflection")
        out[axis] = c
    return out


@dataclass(frozen=True)
class Catalogue:
    """A supplier's parts (unique names), with where they come from.

    ``currency`` is the unit of the prices as the file gave it (``price [EUR]``), for
    messages only.
    """

    parts: tuple[Part, ...]
    name: str = "catalogue"
    source: str = ""
    currency: str = ""
    _index: Mapping[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        parts = self.parts
        if isinstance(parts, Part) or not isinstance(parts, Iterable):
            raise InvalidSystemError("parts", "expected a list of parts")
        parts = tuple(parts)
        if not parts:
            raise InvalidSystemError("parts", "an empty catalogue: at least one part is needed")
        index: dict[str, int] = {}
        for i, p in enumerate(parts):
            if not isinstance(p, Part):
                raise InvalidSystemError(f"parts[{i}]", "expected a Part")
            if p.name in index:
                raise InvalidSystemError(
                    f"parts[{i}].part",
                    f"part {p.name!r} is listed twice (also parts[{index[p.name]}])",
                )
            index[p.name] = i
        object.__setattr__(self, "parts", parts)
        object.__setattr__(self, "_index", index)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parts)

    @property
    def rates(self) -> np.ndarray:
        """Every part's rates, ``(n_parts, 3)`` N/m."""
        return np.array([p.stiffness for p in self.parts])

    @property
    def prices(self) -> np.ndarray:
        """Every part's price (NaN where a part has none)."""
        return np.array([math.nan if p.price is None else p.price for p in self.parts])

    @property
    def max_loads(self) -> np.ndarray:
        """Every part's rated static load, N (``inf`` where a part has none)."""
        return np.array([math.inf if p.max_load is None else p.max_load for p in self.parts])

    @property
    def has_prices(self) -> bool:
        return all(p.price is not None for p in self.parts)

    @property
    def has_curves(self) -> bool:
        """Whether a part has a force-deflection curve."""
        return any(p.curve for p in self.parts)

    def index(self, name: str) -> int:
        """The position of part ``name`` (a one-line error with a suggestion otherwise)."""
        try:
            return self._index[name]
        except KeyError:
            raise InvalidSystemError(
                "part", f"no part {name!r} in {self.name}" + did_you_mean(name, self.names)
            ) from None

    def part(self, name: str) -> Part:
        return self.parts[self.index(name)]

    def __len__(self) -> int:
        return len(self.parts)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (:meth:`from_dict` rebuilds it)."""
        return {
            "name": self.name,
            "source": self.source,
            "currency": self.currency,
            "parts": [p.to_dict() for p in self.parts],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Catalogue:
        parts = data.get("parts")
        if not isinstance(parts, list):
            raise InvalidSystemError("parts", "expected a list of parts")
        built = []
        for i, p in enumerate(parts):
            if not isinstance(p, Mapping):
                raise InvalidSystemError(f"parts[{i}]", "expected a table")
            try:
                built.append(Part(**dict(p)))
            except TypeError as exc:
                raise InvalidSystemError(f"parts[{i}]", str(exc)) from None
            except InvalidSystemError as exc:  # "part.curve.lateral.force": which part
                raise InvalidSystemError(
                    f"parts[{i}]" + exc.key[len("part") :], exc.message
                ) from None
        return cls(
            tuple(built),
            name=str(data.get("name", "catalogue")),
            source=str(data.get("source", "")),
            currency=str(data.get("currency", "")),
        )


def synthetic_catalogue(
    system: Any,
    parts: int,
    seed: int,
    *,
    softest: float = 0.5,
    stiffest: float = 2.0,
    ratio_spread: float = 1.4,
    rated_deflection_m: tuple[float, float] = (0.0015, 0.004),
    name: str = "synthetic",
    prefix: str = "P",
) -> Catalogue:
    """A seeded, synthetic catalogue for ``system``'s mounts (for examples, tests and the
    benchmark: no supplier's data).

    Part ``i`` is a variant of mount ``i mod n``: its compression rate that mount's times a
    log-uniform factor in ``[softest, stiffest]``, its lateral and fore/aft rates in that
    mount's ratios to compression, each times a log-uniform factor in ``[1 / ratio_spread,
    ratio_spread]`` (a soft part is soft on every axis, as a smaller mount of a series is).
    Its rated load is its compression rate times a rated deflection drawn in
    ``rated_deflection_m``; its price grows with the rated load (``4 + 11 (max_load /
    kN)^0.8``) times a maker's factor in 0.85-1.2, to the cent.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> c = synthetic_catalogue(load_problem("v6_diesel"), 12, seed=1)
    >>> len(c), c.has_prices
    (12, True)
    """
    rng = np.random.default_rng(seed)
    base = np.asarray(system.rates, dtype=float)
    out = []
    for i in range(int(parts)):
        template = base[i % len(base)]
        size = np.exp(rng.uniform(np.log(softest), np.log(stiffest)))
        ratios = np.exp(rng.uniform(-np.log(ratio_spread), np.log(ratio_spread), size=2))
        rates = template * size * np.concatenate([[1.0], ratios])
        deflection = rng.uniform(*rated_deflection_m)
        max_load = float(round(rates[0] * deflection, -1))
        price = (4.0 + 11.0 * (max_load / 1000.0) ** 0.8) * rng.uniform(0.85, 1.2)
        out.append(
            Part(
                f"{prefix}-{i + 1:02d}",
                tuple(float(round(k, -2)) for k in rates),
                price=round(float(price), 2),
                max_load=max_load,
            )
        )
    return Catalogue(tuple(out), name=name, source=f"synthetic (seed {seed})", currency="EUR")
