"""Torque roll axis, elastic roll axis and the roll mode.

For a crankshaft (or rotor) axis ``e``:

* the torque roll axis (TRA): the axis a free body turns about under a torque about
  ``e``, direction ``J^-1 e``;
* the elastic roll axis: the rotation of the mounted body under a unit static torque about
  ``e``, ``x = K^-1 [0; e]``; its direction is the rotation part of ``x``, and it passes
  through the point ``(theta x d) / |theta|^2`` relative to the C.G.;
* the roll mode: the mode a torque about ``e`` excites most (largest modal participation
  ``|u_k^T [0; e]|`` of the mass-normalised mode), its axis the rotation part of the mode.

A mount system decoupled about the TRA has all three along one line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mountopt.errors import DesignError
from mountopt.model.eigen import modes
from mountopt.model.system import MountSystem

__all__ = ["RollAxes", "angle_deg", "crank_direction", "roll_axes", "torque_roll_axis"]


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two axes (lines), 0-90 degrees: the sign of a direction is arbitrary."""
    c = abs(float(a @ b)) / (float(np.linalg.norm(a)) * float(np.linalg.norm(b)))
    return math.degrees(math.acos(min(1.0, c)))


@dataclass(frozen=True, eq=False)
class RollAxes:
    """Roll axes of a design (unit directions in body axes; the point in m from the C.G.)."""

    crank_axis: np.ndarray = field(repr=False)
    torque_roll_axis: np.ndarray = field(repr=False)
    elastic_axis: np.ndarray = field(repr=False)
    elastic_axis_point: np.ndarray = field(repr=False)
    roll_mode: int  # 1-based mode number
    roll_mode_axis: np.ndarray = field(repr=False)
    elastic_to_tra_deg: float
    roll_mode_to_tra_deg: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "crank_axis": self.crank_axis.tolist(),
            "torque_roll_axis": self.torque_roll_axis.tolist(),
            "elastic_axis": self.elastic_axis.tolist(),
            "elastic_axis_point_m": self.elastic_axis_point.tolist(),
            "roll_mode": self.roll_mode,
            "roll_mode_axis": self.roll_mode_axis.tolist(),
            "elastic_to_tra_deg": self.elastic_to_tra_deg,
            "roll_mode_to_tra_deg": self.roll_mode_to_tra_deg,
        }


def torque_roll_axis(system: MountSystem, crank_axis: Any = None) -> np.ndarray:
    e = crank_direction(system, crank_axis)
    t = np.linalg.solve(system.body.inertia_matrix, e)
    t = t / np.linalg.norm(t)
    return t if t @ e >= 0 else -t


def crank_direction(system: MountSystem, crank_axis: Any = None) -> np.ndarray:
    """Unit crank (rotor) axis: ``crank_axis`` if given, else the body's; an error if neither."""
    axis = crank_axis if crank_axis is not None else system.body.crank_axis
    if axis is None:
        raise DesignError(
            "no crank axis: set [body] crank_axis in the problem file (or pass crank_axis=)"
        )
    e = np.asarray(axis, dtype=float)
    if e.shape != (3,) or not np.all(np.isfinite(e)) or np.linalg.norm(e) == 0:
        raise DesignError(f"crank axis must be a non-zero 3-vector, got {axis!r}")
    return e / np.linalg.norm(e)


def roll_axes(system: MountSystem, crank_axis: Any = None) -> RollAxes:
    """Torque roll axis, elastic roll axis and roll mode (see the module docs).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> axes = roll_axes(load_problem("v6_diesel"))
    >>> axes.roll_mode in range(1, 7)
    True
    """
    e = crank_direction(system, crank_axis)
    tra = torque_roll_axis(system, e)
    x = np.linalg.solve(system.stiffness_matrix(), np.concatenate([np.zeros(3), e]))
    d, theta = x[:3], x[3:]
    elastic = theta / np.linalg.norm(theta)
    point = np.cross(theta, d) / float(theta @ theta)
    _, u = modes(system.stiffness_matrix(), system.mass_matrix())
    participation = np.abs(u[3:].T @ e)
    k = int(np.argmax(participation))
    axis_k = u[3:, k] / np.linalg.norm(u[3:, k])
    axis_k = axis_k if axis_k @ e >= 0 else -axis_k
    return RollAxes(
        crank_axis=e,
        torque_roll_axis=tra,
        elastic_axis=elastic if elastic @ e >= 0 else -elastic,
        elastic_axis_point=point,
        roll_mode=k + 1,
        roll_mode_axis=axis_k,
        elastic_to_tra_deg=angle_deg(elastic, tra),
        roll_mode_to_tra_deg=angle_deg(axis_k, tra),
    )
