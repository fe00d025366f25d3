"""Plausibility of a mounted body: input that is valid but unlike any mounted machine.

Wrong units are the usual cause (a stiffness in N/mm read as N/m gives 0.1-0.4 Hz; positions
in mm give rotational modes of thousands of Hz). These are notes, never errors: a test rig
may really sit at 0.3 Hz. Each note is one line naming what looks wrong and the likely fix.

The limits, and why:

* natural frequencies between 0.5 and 500 Hz: soft mounts on a heavy body give ~1 Hz, stiff
  bushes on a small unit a few hundred;
* static sag under the weight at most 30 mm (C.G. translation or any mount's deflection):
  elastomer mounts deflect a few mm, the softest air springs a few cm;
* mount positions within 10 m of the C.G.;
* under the weight, the compression axes carry at least half of the mount forces (the sum of
  their magnitudes): a mount is meant to carry its load in compression, and a table or file
  that leaves the angles at 0 puts every compression axis along body X, the weight on the
  fore/aft rates and none on the compression rates (mounts with three equal rates, whose
  orientation changes nothing, are left out); shear mounts that carry the weight by design
  may ignore the note;
* a band (:func:`band_notes`, for the commands that take one) within a factor 10 of some
  natural frequency: one far above them all is usually a speed typed as Hz;
* names without control characters (a carriage return pasted into a mount's name garbles
  a terminal's table; plots show it escaped): one note for the first such name;
* radii of gyration against ``body.dimensions``: no body has a radius of gyration about an
  axis larger than the half-diagonal of its box across that axis (all the mass in the
  corners), and a machine whose radius is below a fifth of a uniform box's is not one body
  of that size.
"""

from __future__ import annotations

import numpy as np

from mountopt.model.eigen import hz, whiten, whitening
from mountopt.model.system import DOF_LABELS, MOUNT_AXES, MountSystem

__all__ = [
    "FAR_FROM_BAND",
    "HIGH_HZ",
    "LOW_HZ",
    "MAX_POSITION_M",
    "MAX_SAG_M",
    "MIN_COMPRESSION_SHARE",
    "band_notes",
    "excitation_orders",
    "plausibility_notes",
]

LOW_HZ = 0.5
HIGH_HZ = 500.0
MAX_SAG_M = 0.03
MAX_POSITION_M = 10.0
MIN_COMPRESSION_SHARE = 0.5
#: A band beyond this factor from every natural frequency is far from them: a speed typed as
#: Hz is 60 / order times the frequency (15-60x at orders 1-4), while ten times above every
#: mode one DOF already transmits about 1 % (1 / (r^2 - 1)), so no redesign is asked for.
FAR_FROM_BAND = 10.0
_MIN_GYRATION_OF_BOX = 0.2


def plausibility_notes(system: MountSystem) -> list[str]:
    """One line per implausible property of ``system`` (empty when all looks like a machine).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> plausibility_notes(load_problem("v6_diesel"))
    []
    """
    notes = []
    f = _frequencies(system)
    if np.all(np.isfinite(f)):
        low, high = f[f < LOW_HZ], f[f > HIGH_HZ]
        if low.size:
            notes.append(
                f"natural frequencies {_span(low)} Hz are below {LOW_HZ} Hz, unlike mounted "
                'machinery: rates in N/mm? say so with [units] stiffness = "N/mm" (or mass '
                "in g, inertia in kg mm^2?)"
            )
        if high.size:
            notes.append(
                f"natural frequencies {_span(high)} Hz are above {HIGH_HZ:g} Hz, unlike mounted "
                'machinery: positions in mm? say so with [units] length = "mm" (or rates far '
                "too stiff, or inertia in t m^2?)"
            )
    far = np.linalg.norm(system.positions - np.asarray(system.body.cg), axis=1)
    if far.max() > MAX_POSITION_M:
        notes.append(
            f"mounts up to {_number(float(far.max()))} m from the C.G.: positions in mm? say so "
            'with [units] length = "mm"'
        )
    notes += _sag_notes(system)
    notes += _axis_notes(system)
    notes += _gyration_notes(system)
    notes += _name_notes(system)
    return notes


def _name_notes(system: MountSystem) -> list[str]:
    """The first name with a control character (``\\r``, ``\\t``), and how many more.

    Examples
    --------
    >>> import dataclasses
    >>> from mountopt import load_problem
    >>> v6 = load_problem("v6_diesel")
    >>> m = dataclasses.replace(v6.mounts[1], name="left\\rfront")
    >>> [note] = _name_notes(dataclasses.replace(v6, mounts=(v6.mounts[0], m, *v6.mounts[2:])))
    >>> print(note[:50])
    mount name 'left\\rfront' holds a control character
    """
    named = [("problem name", system.name)]
    named += [("mount name", m.name) for m in system.mounts]
    named += [("load case name", c.name) for c in system.load_cases]
    named += [("excitation name", e.name) for e in system.excitations]
    bad = [(what, name) for what, name in named if not str(name).isprintable()]
    if not bad:
        return []
    (what, name), more = bad[0], len(bad) - 1
    also = f" (and {more} more name{'s' if more > 1 else ''})" if more else ""
    return [
        f"{what} {name!r} holds a control character{also}: a terminal's table garbles it, "
        "plots show it escaped"
    ]


def _frequencies(system: MountSystem) -> np.ndarray:
    """The natural frequencies (Hz; NaN where they cannot be had), with numpy only: loading a
    file must not import scipy."""
    with np.errstate(all="ignore"):
        a = whiten(system.stiffness_matrix(), whitening(system.mass_matrix()))
        if not np.all(np.isfinite(a)):
            return np.array([np.nan])
        return np.asarray(hz(np.linalg.eigvalsh(a)))


def excitation_orders(system: MountSystem) -> dict[float, tuple[str, ...]]:
    """The engine orders of the problem's excitations, each with the excitations at it."""
    out: dict[float, tuple[str, ...]] = {}
    for e in system.excitations:
        if e.order is not None:
            out[float(e.order)] = (*out.get(float(e.order), ()), e.name)
    return out


def band_notes(system: MountSystem, band: tuple[float, float]) -> list[str]:
    """A note when the band (Hz) lies far from every natural frequency, beyond a factor
    :data:`FAR_FROM_BAND`: nothing is near it to move out, and the likely cause is a speed
    typed as a frequency (600-750 rpm given as Hz), so the note gives the band in Hz at the
    problem's engine orders (or at order 1).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> band_notes(load_problem("v6_diesel"), (9, 13.5))
    []
    >>> band_notes(load_problem("v6_diesel_idle"), (600, 750))[0][:60]
    'the band 600-750 Hz lies far above every natural frequency ('
    """
    f = _frequencies(system)
    if not np.all(np.isfinite(f)) or not f.size:
        return []
    lo, hi = band
    top, bottom = float(f.max()), float(f.min())
    if lo > FAR_FROM_BAND * top:
        orders = excitation_orders(system) or {1.0: ()}
        at = "; ".join(
            f"{_number(n * lo / 60)}-{_number(n * hi / 60)} Hz at order {n:g}"
            + (f" ({', '.join(names)})" if names else "")
            for n, names in orders.items()
        )
        return [
            f"the band {lo:g}-{hi:g} Hz lies far above every natural frequency (the highest "
            f"{top:.4g} Hz, {lo / top:.0f}x below it): rpm? a frequency is order x rpm / 60, "
            f"divide by 60 per order: {at}"
        ]
    if 0 < hi < bottom / FAR_FROM_BAND:
        return [
            f"the band {lo:g}-{hi:g} Hz lies far below every natural frequency (the lowest "
            f"{bottom:.4g} Hz, {bottom / hi:.0f}x above it): nothing is near it to move out; "
            "the band in other units than Hz?"
        ]
    return []


def _number(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:,.0f}"


def _span(values: np.ndarray) -> str:
    lo, hi = float(values.min()), float(values.max())
    return _number(lo) if np.isclose(lo, hi) else f"{_number(lo)}-{_number(hi)}"


def _under_the_weight(system: MountSystem) -> tuple[np.ndarray, np.ndarray] | None:
    """The static solve under the weight: the C.G.'s motion and every mount's deflection
    along its own axes (``(n, 3)``), or None without gravity or a solution."""
    from mountopt.model.assembly import mount_deflections  # the static solve's own kernel

    weight = system.static_loads()["gravity"]
    if not np.any(weight):
        return None
    with np.errstate(all="ignore"):
        try:
            x = np.linalg.solve(system.stiffness_matrix(), weight)
            d = np.asarray(
                mount_deflections(
                    list(system.positions), list(system.orientations), x, system.body.cg
                )
            )
        except (np.linalg.LinAlgError, ValueError):
            return None
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(d))):
        return None
    return x, d.reshape(len(system.mounts), 3)


def _sag_notes(system: MountSystem) -> list[str]:
    solved = _under_the_weight(system)
    if solved is None:
        return []
    x, d = solved
    with np.errstate(all="ignore"):  # a finite sag of 1e298 m overflows when squared
        cg = float(np.linalg.norm(x[:3]))
    worst = float(np.max(np.abs(d))) if d.size else 0.0
    if max(cg, worst) <= MAX_SAG_M:
        return []
    sag = max(cg, worst)
    shown = f"{_number(1000 * sag)} mm" if np.isfinite(1000 * sag) else "beyond floating point"
    return [
        f"the static sag under the weight is {shown} (more than "
        f"{1000 * MAX_SAG_M:g} mm): rates too soft for the mass, or rates in N/mm and the "
        'mass in kg? say so with [units] stiffness = "N/mm"'
    ]


def _axis_notes(system: MountSystem) -> list[str]:
    """The weight carried mostly across the mounts' compression axes: the angles left at
    their default (compression along body X), the usual cause."""
    solved = _under_the_weight(system)
    if solved is None:
        return []
    rates = system.static_rates
    forces = np.abs(rates * solved[1])  # (n, 3): compression, lateral, fore/aft
    # a mount with three equal rates has no axis that matters: its orientation changes nothing
    forces = forces[rates.max(axis=1) > (1 + 1e-6) * rates.min(axis=1)]
    total = float(np.linalg.norm(forces, axis=1).sum())
    if not total > 0:
        return []
    share = float(forces[:, 0].sum()) / total
    if share >= MIN_COMPRESSION_SHARE:
        return []
    carried = MOUNT_AXES[1 + int(np.argmax(forces[:, 1:].sum(axis=0)))].replace("_", "/")
    return [
        f"the weight loads the mounts mostly in shear (their compression axes carry "
        f"{100 * share:.0f} % of the mount forces under it, the {carried} rates most): "
        "with theta_x, theta_y, theta_z all 0 a mount's compression axis is body X, so a mount "
        "under a vertical load needs theta_y = -90 (orientation = [0, -90, 0], a mount "
        "table's theta_y column, or compression_axis = [0, 0, 1])"
    ]


def _gyration_notes(system: MountSystem) -> list[str]:
    body = system.body
    if body.dimensions is None:
        return []
    box = np.asarray(body.dimensions, dtype=float)
    inertia = np.asarray(body.inertia, dtype=float)
    notes = []
    for i, axis in enumerate(DOF_LABELS[3:]):
        others = [j for j in range(3) if j != i]
        radius = float(np.sqrt(max(inertia[i, i], 0.0) / body.mass))
        corner = float(np.sqrt(np.sum((box[others] / 2) ** 2)))  # all mass in the corners
        uniform = float(np.sqrt(np.sum(box[others] ** 2) / 12))  # a solid box
        if radius > corner * (1 + 1e-9):
            notes.append(
                f"body.inertia: the radius of gyration about {axis[-1]} is {radius:.3g} m, more "
                f"than any body of body.dimensions can have ({corner:.3g} m, all the mass in "
                'its corners): inertia in kg mm^2? say so with [units] inertia = "kg*mm^2"'
                " (or dimensions in mm?)"
            )
        elif radius < _MIN_GYRATION_OF_BOX * uniform:
            notes.append(
                f"body.inertia: the radius of gyration about {axis[-1]} is {radius:.3g} m, under "
                f"a fifth of a uniform box of body.dimensions ({uniform:.3g} m): the mass in g, "
                "or the inertia or dimensions in other units?"
            )
    return notes
