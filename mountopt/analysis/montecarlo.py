"""Robustness to mount tolerances: Monte Carlo over rates, positions and angles.

Every rate of every mount, every position coordinate and every angle varies independently
by its tolerance (uniform within +-tolerance, or normal with the tolerance as standard
deviation); all samples are analysed at once (:func:`~mountopt.analysis.batch.frequencies_batch`).
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.analysis.batch import frequencies_batch, modes_batch
from mountopt.errors import (
    DesignError,
    Keyword,
    MountoptWarning,
    check_count,
    check_seed,
    did_you_mean,
)
from mountopt.model.system import MountSystem
from mountopt.model.validate import check_band

log = logging.getLogger("mountopt")

if TYPE_CHECKING:  # tables are pandas objects, imported on first use
    import pandas as pd

__all__ = [
    "MonteCarloResult",
    "Tolerances",
    "descending_order",
    "monte_carlo",
    "tolerance_effects",
    "tolerance_sensitivity",
]


@dataclass(frozen=True)
class Tolerances:
    """Mount tolerances: ``stiffness`` (fraction of each rate), ``position`` (m), angles (deg).

    Examples
    --------
    >>> Tolerances(stiffness=0.15).orientation
    0.0
    """

    stiffness: float = 0.15
    position: float = 0.0
    orientation: float = 0.0
    distribution: str = "uniform"

    def __post_init__(self) -> None:
        for name in ("stiffness", "position", "orientation"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not np.isfinite(v):
                raise DesignError(f"tolerance {name} must be a non-negative number, got {v!r}")
            if v < 0:  # in the unit the command line takes it in (stiffness=5: 5 %)
                shown = {"stiffness": f"{100 * v:g} %", "position": f"{v:g} m"}
                raise DesignError(
                    f"tolerance {name} must not be negative, got {shown.get(name, f'{v:g} deg')}"
                )
        if self.stiffness >= 1 and self.distribution == "uniform":
            raise DesignError("stiffness tolerance must be below 1 (100 %)")
        if self.distribution not in ("uniform", "normal"):
            raise DesignError(
                Keyword("distribution"),
                f" must be 'uniform' or 'normal', got {self.distribution!r}",
            )

    @classmethod
    def from_mapping(cls, values: Mapping[str, float] | None) -> Tolerances:
        values = dict(values or {})
        unknown = set(values) - {"stiffness", "position", "orientation", "distribution"}
        if unknown:
            k = sorted(unknown)[0]
            raise DesignError(
                f"unknown tolerance {k!r}"
                + did_you_mean(k, ["stiffness", "position", "orientation"])
            )
        return cls(**{"stiffness": 0.0, **values})

    def describe(self) -> str:
        """What is drawn, in words.

        Examples
        --------
        >>> Tolerances(stiffness=0.15, position=0.002).describe()
        'every rate +-15 %, every position coordinate +-2 mm (uniform)'
        >>> Tolerances(orientation=2, distribution="normal").describe()
        'every rate 15 %, every angle 2 deg (normal: standard deviations)'
        """
        pm = "+-" if self.distribution == "uniform" else ""
        parts = [
            f"every {what} {pm}{value:g} {unit}"
            for what, value, unit in (
                ("rate", 100 * self.stiffness, "%"),
                ("position coordinate", 1e3 * self.position, "mm"),
                ("angle", self.orientation, "deg"),
            )
            if value
        ]
        how = "uniform" if self.distribution == "uniform" else "normal: standard deviations"
        return f"{', '.join(parts) or 'no tolerance'} ({how})"

    def draw(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        if self.distribution == "uniform":
            return rng.uniform(-1.0, 1.0, size=shape)
        return rng.standard_normal(size=shape)


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Sampled natural frequencies of a design under mount tolerances."""

    system: MountSystem
    tolerances: Tolerances
    frequencies_hz: np.ndarray = field(repr=False)  # (samples, 6), ascending per sample
    band: tuple[float, float] | None
    seed: int | None
    dominant_shares: np.ndarray | None = field(default=None, repr=False)  # (samples, 6)

    @property
    def samples(self) -> int:
        return int(self.frequencies_hz.shape[0])

    def summary_columns(self) -> dict[str, np.ndarray]:
        """The columns of :attr:`summary` by name, as arrays (mode 1 first; no pandas)."""
        from mountopt.analysis.modal import natural_frequencies

        f = self.frequencies_hz
        q = np.percentile(f, [1, 5, 50, 95, 99], axis=0)
        out = {
            "nominal": natural_frequencies(self.system),
            "mean": f.mean(axis=0),
            "std": f.std(axis=0),
            "p1": q[0],
            "p5": q[1],
            "p50": q[2],
            "p95": q[3],
            "p99": q[4],
            "min": f.min(axis=0),
            "max": f.max(axis=0),
        }
        if self.band is not None:
            out["p_in_band"] = self.mode_in_band_probability
        return out

    @property
    def summary(self) -> pd.DataFrame:
        """Per mode: nominal, mean, std, 1/5/50/95/99th percentiles, min, max (Hz)."""
        return _by_mode(self.summary_columns())

    def share_columns(self) -> dict[str, np.ndarray]:
        """The columns of :attr:`share_summary` by name, as arrays (no pandas)."""
        if self.dominant_shares is None:
            raise DesignError("no energy shares: monte_carlo(..., shares=True)")
        s = 100.0 * self.dominant_shares
        q = np.percentile(s, [1, 5], axis=0)
        return {"mean": s.mean(axis=0), "p1": q[0], "p5": q[1], "min": s.min(axis=0)}

    @property
    def share_summary(self) -> pd.DataFrame:
        """Per mode (by frequency): the dominant DOF's energy share (%) across the samples:
        mean, 1st and 5th percentiles, min."""
        return _by_mode(self.share_columns())

    @property
    def mode_in_band_probability(self) -> np.ndarray:
        lo, hi = self._band()
        f = self.frequencies_hz
        return ((f > lo) & (f < hi)).mean(axis=0)

    @property
    def any_in_band_probability(self) -> float:
        """Probability that at least one natural frequency lies inside the band."""
        lo, hi = self._band()
        f = self.frequencies_hz
        return float(((f > lo) & (f < hi)).any(axis=1).mean())

    @property
    def clear_probability(self) -> float:
        """Probability that every natural frequency lies outside the band (the reliability)."""
        return 1.0 - self.any_in_band_probability

    @property
    def clear_interval(self) -> tuple[float, float]:
        """95 % (Wilson) interval of :attr:`clear_probability`."""
        from mountopt.analysis.reliability import wilson_interval

        return wilson_interval(round(self.clear_probability * self.samples), self.samples)

    @property
    def most_often_in_band(self) -> tuple[int, float] | None:
        """The mode (1-based, by frequency) that falls into the band most often, and how
        often; None if none ever does."""
        p = self.mode_in_band_probability
        k = int(np.argmax(p))
        return (k + 1, float(p[k])) if p[k] > 0 else None

    def _band(self) -> tuple[float, float]:
        if self.band is None:
            raise DesignError("no band given to monte_carlo")
        return self.band

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "samples": self.samples,
            "seed": self.seed,
            "tolerances": {
                "stiffness": self.tolerances.stiffness,
                "position_m": self.tolerances.position,
                "orientation_deg": self.tolerances.orientation,
                "distribution": self.tolerances.distribution,
            },
            "summary": _listed(self.summary_columns()),
        }
        if self.band is not None:
            out["band_hz"] = list(self.band)
            out["any_in_band_probability"] = self.any_in_band_probability
            out["reliability_pct"] = 100.0 * self.clear_probability
            out["reliability_ci_pct"] = [100.0 * p for p in self.clear_interval]
            most = self.most_often_in_band
            out["most_often_in_band_mode"] = None if most is None else most[0]
        if self.dominant_shares is not None:
            out["dominant_share_pct"] = _listed(self.share_columns())
        return out


def _by_mode(columns: dict[str, np.ndarray]) -> pd.DataFrame:
    import pandas as pd

    return pd.DataFrame(columns, index=pd.Index(range(1, 7), name="mode"))


def _listed(columns: dict[str, np.ndarray]) -> dict[str, list[Any]]:
    """Columns as JSON lists, the mode numbers first (as ``reset_index().to_dict("list")``)."""
    return {"mode": list(range(1, 7)), **{k: np.asarray(v).tolist() for k, v in columns.items()}}


#: Largest Monte Carlo: 10 million samples keep about 1 GB of results (frequencies and shares).
MAX_SAMPLES = 10_000_000
#: Numbers per drawn array in one chunk (about 16 MB): memory stays flat for any size.
CHUNK_VALUES = 2_000_000
#: A run longer than this says how far it is, at most this often (INFO on the ``mountopt``
#: logger; the command line prints it): 2,000 mounts with position tolerances take minutes.
PROGRESS_EVERY_S = 10.0


def monte_carlo(
    system: MountSystem,
    tolerances: Tolerances | Mapping[str, float] | None = None,
    *,
    samples: int = 100_000,
    seed: int | None = 0,
    band: Sequence[float] | None = None,
    shares: bool = True,
) -> MonteCarloResult:
    """Sample the natural frequencies under mount tolerances.

    Parameters
    ----------
    system : MountSystem
    tolerances : Tolerances or mapping
        Default ``Tolerances()``: +-15 % on every rate, uniform.
    samples, seed
        Number of samples and the seed of the generator.
    band : (lo, hi), optional
        Undesirable band, for the in-band probabilities.
    shares : bool
        Also the energy share of each mode's dominant DOF in every sample (decoupling under
        tolerances; about twice the time of frequencies alone).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> mc = monte_carlo(load_problem("v6_diesel"), samples=2000, band=(9.0, 13.5))
    >>> 0.99 < mc.any_in_band_probability <= 1.0
    True
    """
    tol = (
        tolerances
        if isinstance(tolerances, Tolerances)
        else (Tolerances() if tolerances is None else Tolerances.from_mapping(tolerances))
    )
    samples = check_count("samples", samples, MAX_SAMPLES, "the results alone would take gigabytes")
    check_seed(seed)
    if band is not None:
        band = check_band(band)
    rng = np.random.default_rng(seed)
    n = len(system.mounts)
    # draw and solve in chunks of about CHUNK_VALUES numbers per drawn array, so memory stays
    # flat with samples and mounts (one generator, drawn in order: the chunk size is fixed
    # for a problem, so a seed gives the same samples every time)
    chunk = max(1, CHUNK_VALUES // (3 * n))
    f = np.empty((samples, 6))
    dominant = np.empty((samples, 6)) if shares else None
    began = said = time.perf_counter()
    for start in range(0, samples, chunk):
        now = time.perf_counter()
        if start and now - said >= PROGRESS_EVERY_S:
            left = (now - began) * (samples - start) / start
            log.info(f"Monte Carlo: {start:,} of {samples:,} samples, about {left:.0f} s left")
            said = now
        stop = min(samples, start + chunk)
        shape = (stop - start, n, 3)
        rates = (
            system.rates[None] * (1.0 + tol.stiffness * tol.draw(rng, shape))
            if tol.stiffness
            else None
        )
        positions = (
            system.positions[None] + tol.position * tol.draw(rng, shape) if tol.position else None
        )
        angles = (
            system.orientations[None] + tol.orientation * tol.draw(rng, shape)
            if tol.orientation
            else None
        )
        if rates is None and positions is None and angles is None:
            rates = np.broadcast_to(system.rates[None], shape)
        if rates is not None:
            rates = np.clip(rates, 0.0, None)  # a normal draw can cross zero: no negative rates
        if shares:
            f[start:stop], _, dominant[start:stop] = modes_batch(
                system, positions=positions, rates=rates, orientations=angles, assign=False
            )
        else:
            f[start:stop] = frequencies_batch(
                system, positions=positions, rates=rates, orientations=angles
            )
    if dominant is not None:
        dominant.setflags(write=False)
    f.setflags(write=False)
    return MonteCarloResult(system, tol, f, None if band is None else tuple(band), seed, dominant)


def tolerance_sensitivity(
    system: MountSystem, tolerances: Tolerances | None = None, top: int = 3
) -> pd.DataFrame:
    """Which parameter moves which frequency most: ``|d f / d p| x tolerance`` per mode.

    Per-mount stiffness here is the common factor of a mount's rates. Returns, per mode, the
    ``top`` parameters with the largest first-order frequency change at the tolerance; modes
    of a repeated frequency have none (no derivative) and are listed in
    ``attrs["undefined_modes"]``.
    """
    import pandas as pd

    rows, undefined = tolerance_effects(system, tolerances, top)
    out = pd.DataFrame(rows)
    out.attrs["undefined_modes"] = undefined
    return out


def descending_order(values: Any) -> np.ndarray:
    """Indices that sort ``values`` (no NaN) largest first, equal values in the order pandas'
    ``sort_values(ascending=False)`` gives them (its ``nargsort``: numpy's quicksort of the
    reversed array, reversed), so tables written without pandas match those written with."""
    v = np.asarray(values, dtype=float)
    idx = np.arange(v.size)[::-1]
    return idx[v[::-1].argsort(kind="quicksort")][::-1]


def tolerance_effects(
    system: MountSystem, tolerances: Tolerances | None = None, top: int = 3
) -> tuple[list[dict[str, Any]], list[int]]:
    """The rows of :func:`tolerance_sensitivity` as dicts (no pandas): mode, mount, group,
    parameter, ``delta_f_hz``; per mode the largest first. And the modes (1-based) of a
    repeated frequency, which have no rows (no derivative)."""
    from mountopt.analysis.sensitivity import sensitivity_arrays

    tol = tolerances or Tolerances()
    with warnings.catch_warnings():  # repeated modes: NaN, left out (said as ``undefined``)
        warnings.simplefilter("ignore", MountoptWarning)
        params, df = sensitivity_arrays(system)
    spread = {"position": tol.position, "stiffness": tol.stiffness, "orientation": tol.orientation}
    weight = np.array([spread[p.group] for p in params])
    rows = []
    undefined = [k + 1 for k in range(df.shape[1]) if np.isnan(df[:, k]).all()]
    for k in range(df.shape[1]):
        if k + 1 in undefined:
            continue
        effect = np.abs(df[:, k]) * weight
        for j in descending_order(effect)[:top]:
            if effect[j] > 0:
                p = params[j]
                rows.append(
                    {
                        "mode": k + 1,
                        "mount": p.mount,
                        "group": p.group,
                        "parameter": p.name,
                        "delta_f_hz": float(effect[j]),
                    }
                )
    return rows, undefined
