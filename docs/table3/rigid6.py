"""Independent 6-DOF rigid body on N linear mounts (Spiekermann, Radcliffe & Goodman 1985).

DOF x = [x, y, z, rx, ry, rz] of the C.G. (m, rad).
M = blockdiag(m I3, J), J the tabulated inertia tensor about the C.G. (as written).
Mount at r (from the C.G.): body-frame deflection d = [I3, -skew(r)] x = T x.
Mount local axes (compression, lateral, fore/aft) = columns of R = Rz(tz) Ry(ty) Rx(tx)
(fixed-axis X, then Y, then Z). Local deflection q = R^T T x, force k*q.
K = sum_m T^T R diag(k) R^T T.
Eigen: K u = lam M u, f = sqrt(lam)/(2 pi).

Analytic derivatives (mass-normalised u_i, simple eigenvalues):
  d lam_i / d ln k_{m,a}  = k_{m,a} (A_m u_i)_a^2,          A_m = R_m^T T_m
  d lam_i / d theta_{m,b} = 2 (A'_{m,b} u_i) . (diag(k_m) A_m u_i),  A' = (dR/dtheta)^T T
  d f_i = d lam_i / (8 pi^2 f_i)
"""

import numpy as np


def skew(r):
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def drx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[0, 0, 0], [0, -s, -c], [0, c, -s]])


def dry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, 0, c], [0, 0, 0], [-c, 0, -s]])


def drz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, -c, 0], [c, -s, 0], [0, 0, 0]])


def rotation(angles_rad):
    a, b, c = angles_rad
    return rz(c) @ ry(b) @ rx(a)


def rotation_derivs(angles_rad):
    a, b, c = angles_rad
    return (rz(c) @ ry(b) @ drx(a), rz(c) @ dry(b) @ rx(a), drz(c) @ ry(b) @ rx(a))


class Rigid6:
    def __init__(self, mass, inertia, positions, rates, angles_deg, cg=(0, 0, 0)):
        self.M = np.zeros((6, 6))
        self.M[:3, :3] = mass * np.eye(3)
        self.M[3:, 3:] = np.asarray(inertia, float)
        self.L = np.linalg.cholesky(self.M)
        self.Linv = np.linalg.inv(self.L)
        cg = np.asarray(cg, float)
        self.r = [np.asarray(p, float) - cg for p in positions]
        self.T = [np.hstack([np.eye(3), -skew(r)]) for r in self.r]
        self.k0 = np.asarray(rates, float)  # (n, 3)
        self.th0 = np.radians(np.asarray(angles_deg, float))  # (n, 3)
        self.n = len(self.r)

    def modes(self, k=None, th=None):
        """Return f (6,), mass-normalised U (6,6), and per-mount A_m matrices."""
        k = self.k0 if k is None else k
        th = self.th0 if th is None else th
        K = np.zeros((6, 6))
        A = []
        for m in range(self.n):
            Am = rotation(th[m]).T @ self.T[m]
            A.append(Am)
            K += Am.T @ (k[m][:, None] * Am)
        Ks = self.Linv @ K @ self.Linv.T
        lam, V = np.linalg.eigh(0.5 * (Ks + Ks.T))
        U = self.Linv.T @ V
        f = np.sqrt(np.abs(lam)) / (2 * np.pi) * np.sign(lam)
        return f, U, A, K

    def freqs(self, k=None, th=None):
        return self.modes(k, th)[0]

    def jac(self, k=None, th=None, with_angles=False):
        """f (6,), df/dln k (6, 3n), and optionally df/dtheta (6, 3n) (per rad)."""
        k = self.k0 if k is None else k
        th = self.th0 if th is None else th
        f, U, A, _ = self.modes(k, th)
        Jk = np.zeros((6, 3 * self.n))
        Ja = np.zeros((6, 3 * self.n)) if with_angles else None
        for m in range(self.n):
            Q = A[m] @ U  # (3, 6): local deflections per mode
            Jk[:, 3 * m : 3 * m + 3] = (k[m][:, None] * Q**2).T
            if with_angles:
                dR = rotation_derivs(th[m])
                for b in range(3):
                    Qb = dR[b].T @ self.T[m] @ U
                    Ja[:, 3 * m + b] = 2 * np.sum(Qb * (k[m][:, None] * Q), axis=0)
        scale = 1.0 / (8 * np.pi**2 * f)
        Jk *= scale[:, None]
        if with_angles:
            Ja *= scale[:, None]
        return f, Jk, Ja


class FastRigid6:
    """Vectorised version of Rigid6 for fitting: parameters are log rate factors (3n)
    and angle offsets (3n, rad). Rows of A are the mounts' local axes (c, l, f per mount)."""

    def __init__(self, base: Rigid6):
        self.b = base
        self.n = base.n
        self.k0 = base.k0.reshape(-1)
        self.th0 = base.th0.copy()
        self.Linv = base.Linv
        self.Tall = np.stack(base.T)  # (n, 3, 6)
        self.A0 = self._A(self.th0)

    def _A(self, th):
        return np.concatenate([rotation(th[m]).T @ self.Tall[m] for m in range(self.n)])

    def _dA(self, th):
        out = np.zeros((3 * self.n, 3 * self.n, 6))  # [param (m,b), row (m,a), dof]
        for m in range(self.n):
            dR = rotation_derivs(th[m])
            for b in range(3):
                out[3 * m + b, 3 * m : 3 * m + 3] = dR[b].T @ self.Tall[m]
        return out

    def eval(self, logk, dth=None, want_angle_jac=False):
        k = self.k0 * np.exp(logk)
        if dth is None:
            A = self.A0
            th = self.th0
        else:
            th = self.th0 + dth.reshape(self.n, 3)
            A = self._A(th)
        B = A @ self.Linv.T  # (3n, 6)
        Ks = B.T @ (k[:, None] * B)
        lam, V = np.linalg.eigh(Ks)
        U = self.Linv.T @ V
        f = np.sqrt(np.abs(lam)) / (2 * np.pi) * np.sign(lam)
        Q = A @ U  # (3n, 6)
        scale = 1.0 / (8 * np.pi**2 * f)
        Jk = (k[:, None] * Q**2).T * scale[:, None]  # (6, 3n)
        Ja = None
        if want_angle_jac:
            dA = self._dA(th)  # (3n, 3n, 6)
            Qb = dA @ U  # (3n params, 3n rows, 6 modes)
            Ja = 2 * np.einsum("prj,rj->jp", Qb, k[:, None] * Q) * scale[:, None]
        return f, Jk, Ja


def _rx_all(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    R = np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)
    D = np.stack([np.stack([z, z, z], -1), np.stack([z, -s, -c], -1), np.stack([z, c, -s], -1)], -2)
    return R, D


def _ry_all(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    R = np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)
    D = np.stack([np.stack([-s, z, c], -1), np.stack([z, z, z], -1), np.stack([-c, z, -s], -1)], -2)
    return R, D


def _rz_all(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    R = np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)
    D = np.stack([np.stack([-s, -c, z], -1), np.stack([c, -s, z], -1), np.stack([z, z, z], -1)], -2)
    return R, D


class VecRigid6(FastRigid6):
    """FastRigid6 with the rotations of all mounts built at once (same results)."""

    def _A(self, th):
        Rx, _ = _rx_all(th[:, 0])
        Ry, _ = _ry_all(th[:, 1])
        Rz, _ = _rz_all(th[:, 2])
        R = Rz @ Ry @ Rx
        return np.einsum("nji,njk->nik", R, self.Tall).reshape(3 * self.n, 6)

    def _dA(self, th):
        Rx, Dx = _rx_all(th[:, 0])
        Ry, Dy = _ry_all(th[:, 1])
        Rz, Dz = _rz_all(th[:, 2])
        dRs = [Rz @ Ry @ Dx, Rz @ Dy @ Rx, Dz @ Ry @ Rx]  # each (n, 3, 3)
        out = np.zeros((3 * self.n, 3 * self.n, 6))
        for b in range(3):
            blk = np.einsum("nji,njk->nik", dRs[b], self.Tall)  # (n, 3, 6)
            for m in range(self.n):
                out[3 * m + b, 3 * m : 3 * m + 3] = blk[m]
        return out

    def eval(self, logk, dth=None, want_angle_jac=False):
        k = self.k0 * np.exp(logk)
        if dth is None:
            A, th = self.A0, self.th0
        else:
            th = self.th0 + np.reshape(dth, (self.n, 3))
            Rx, Dx = _rx_all(th[:, 0])
            Ry, Dy = _ry_all(th[:, 1])
            Rz, Dz = _rz_all(th[:, 2])
            A = np.einsum("nji,njk->nik", Rz @ Ry @ Rx, self.Tall).reshape(3 * self.n, 6)
        B = A @ self.Linv.T
        lam, V = np.linalg.eigh(B.T @ (k[:, None] * B))
        U = self.Linv.T @ V
        f = np.sqrt(np.abs(lam)) / (2 * np.pi) * np.sign(lam)
        Q = A @ U
        scale = 1.0 / (8 * np.pi**2 * f)
        Jk = (k[:, None] * Q**2).T * scale[:, None]
        Ja = None
        if want_angle_jac:
            KQ = (k[:, None] * Q).reshape(self.n, 3, 6)
            Ja = np.empty((6, self.n, 3))
            for b, dR in enumerate((Rz @ Ry @ Dx, Rz @ Dy @ Rx, Dz @ Ry @ Rx)):
                QB = np.einsum("nji,njk->nik", dR, self.Tall) @ U  # (n, 3, 6)
                Ja[:, :, b] = 2 * np.einsum("naj,naj->jn", QB, KQ)
            Ja = Ja.reshape(6, 3 * self.n) * scale[:, None]
        return f, Jk, Ja
