"""Array operations shared by the numpy analysis and the CasADi optimisation.

The physics in :mod:`mountopt.model.assembly` is written once against the small
interface below. :class:`NumpyOps` works on arrays with any leading batch dimensions
(``(..., 3)`` vectors, ``(..., 3, 3)`` matrices), which gives vectorised analysis of many
designs at once; :class:`CasadiOps` works on CasADi ``SX``/``MX``/``DM`` column vectors and
matrices, which gives exact derivatives for IPOPT. ``@`` is matrix multiplication in both.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["CasadiOps", "NumpyOps", "ops_for"]


class NumpyOps:
    """Operations on numpy arrays; vectors are ``(..., n)``, matrices ``(..., n, m)``."""

    name = "numpy"
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)

    @staticmethod
    def entry(v: Any, i: int) -> Any:
        return np.asarray(v)[..., i]

    @staticmethod
    def matrix(rows: list[list[Any]]) -> np.ndarray:
        flat = np.broadcast_arrays(*[np.asarray(x, dtype=float) for row in rows for x in row])
        out = np.stack(flat, axis=-1)
        return out.reshape((*out.shape[:-1], len(rows), len(rows[0])))

    @staticmethod
    def transpose(a: Any) -> np.ndarray:
        return np.swapaxes(a, -1, -2)

    @staticmethod
    def diag(v: Any) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return v[..., :, None] * np.eye(v.shape[-1])

    @staticmethod
    def block(rows: list[list[Any]]) -> np.ndarray:
        parts = [np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in row]) for row in rows]
        return np.concatenate([np.concatenate(p, axis=-1) for p in parts], axis=-2)

    @staticmethod
    def column(v: Any) -> np.ndarray:
        return np.asarray(v, dtype=float)

    @staticmethod
    def eye(n: int) -> np.ndarray:
        return np.eye(n)


class CasadiOps:
    """Operations on CasADi expressions; vectors are ``(n, 1)`` columns."""

    name = "casadi"

    def __init__(self) -> None:
        import casadi

        self._ca = casadi

    def cos(self, x: Any) -> Any:
        return self._ca.cos(x)

    def sin(self, x: Any) -> Any:
        return self._ca.sin(x)

    @staticmethod
    def entry(v: Any, i: int) -> Any:
        return v[i]

    def matrix(self, rows: list[list[Any]]) -> Any:
        ca = self._ca
        return ca.vertcat(*[ca.horzcat(*row) for row in rows])

    @staticmethod
    def transpose(a: Any) -> Any:
        return a.T

    def diag(self, v: Any) -> Any:
        return self._ca.diag(v)

    def block(self, rows: list[list[Any]]) -> Any:
        return self._ca.blockcat(rows)

    def column(self, v: Any) -> Any:
        if isinstance(v, np.ndarray | list | tuple):
            return self._ca.DM(np.asarray(v, dtype=float).reshape(-1, 1))
        return v

    def eye(self, n: int) -> Any:
        return self._ca.DM.eye(n)


def _is_casadi(x: Any) -> bool:
    return type(x).__module__.startswith("casadi")


def ops_for(*values: Any) -> NumpyOps | CasadiOps:
    """Return the operations that fit ``values``: CasADi if any of them is a CasADi object.

    Examples
    --------
    >>> ops_for([1.0, 2.0, 3.0]).name
    'numpy'
    """
    if any(_is_casadi(v) for v in values):
        return CasadiOps()
    return NumpyOps()
