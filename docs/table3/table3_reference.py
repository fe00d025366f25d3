#!/usr/bin/env python
"""Independent reference: fit the 1985 ENGSIM V-6 rigid-body model to the Table 3 modal test.

Model (own implementation, rigid6.py, written from the paper's equations as transcribed in
the paper (Spiekermann, Radcliffe & Goodman 1985); mountopt is NOT imported):
  M = blockdiag(m I3, J);  K = sum_m T_m^T R_m diag(kc, kl, kf) R_m^T T_m,
  T_m = [I3, -skew(r_m)],  R = Rz(tz) Ry(ty) Rx(tx);  K u = lam M u, f = sqrt(lam)/2pi.
Frequency derivatives are analytic (eigenvalue perturbation), checked against finite
differences in this script.

Fits (scipy.optimize.least_squares, dogbox, many seeded starts; start 0 = nominal design):
  parameters  rates:        x = ln(k / k0)                     (12)
              rates+angles: x = [ln(k / k0), dtheta / 10 deg]  (12 + 12)
              stiffness:    x = ln(s_m), one factor per mount   (4)
  residual    f_model[paired] - f_meas  (Hz, 5 modes)
              pairing "sorted":  measured mode i <-> model mode i (i = 1..5)
              pairing "nearest": one-to-one nearest frequency without MAC: the 5 measured
                                 modes against 5 of the 6 model modes, order kept, the
                                 skipped model mode chosen to minimise the squared error
                                 (this is the optimal one-to-one assignment for sorted lists)
  bound       none, or rates in [0.1, 10] x nominal and angles within +-30 deg of nominal
  prior       none, or extra residuals w (k/k0 - 1)/0.10 and w dtheta/10deg, i.e. w Hz per
              10 % rate change or 10 deg; w = 0.01 Hz "small prior".
  RMS         sqrt(mean of the 5 squared frequency residuals), prior terms excluded.

Run:  nice python docs/table3/table3_reference.py   (about 1 min on 2 cores)
"""

import os
import sys
import time
import tomllib
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import contextlib

from rigid6 import Rigid6, VecRigid6

ROOT = Path(__file__).resolve().parents[2]  # the repository

PROBLEM = str(ROOT / "problems" / "v6_diesel.toml")
TABLE3 = str(ROOT / "problems" / "measured" / "v6_diesel_table3.toml")
PAPER_T2 = np.array([4.47, 5.97, 7.48, 9.87, 12.26, 16.46])  # paper, Table 2 (16.46 in the OCR)
NAMES = [f"{m}.{a}" for m in range(1, 5) for a in ("comp", "lat", "fore")]
ANAMES = [f"{m}.th{a}" for m in range(1, 5) for a in ("X", "Y", "Z")]
W_SMALL = 0.01  # Hz per 10 % change / per 10 deg
RATE_BOUND = np.log(10.0)
ANG_BOUND = 3.0  # units of 10 deg -> +-30 deg
N_STARTS = {"rates": 120, "rates+angles": 50, "stiffness": 60}


def load():
    with open(PROBLEM, "rb") as fh:
        P = tomllib.load(fh)
    with open(TABLE3, "rb") as fh:
        T3 = tomllib.load(fh)
    b, ms = P["body"], P["mounts"]
    base = Rigid6(
        b["mass"],
        b["inertia"],
        [m["position"] for m in ms],
        [m["stiffness"] for m in ms],
        [m.get("orientation", [0, 0, 0]) for m in ms],
        b.get("cg", (0, 0, 0)),
    )
    modes = sorted(T3["modes"], key=lambda d: d["model_mode"])
    fmeas = np.array([d["frequency_hz"] for d in modes])
    return P, base, fmeas


P, BASE, FMEAS = load()
MODEL = VecRigid6(BASE)
G_STIFF = np.kron(np.eye(4), np.ones((3, 1)))  # (12, 4): one factor per mount


# ----------------------------------------------------------------------------- model glue
def freqs_and_jac(kind, x):
    """6 model frequencies and df/dx (6 x nx)."""
    if kind == "rates":
        f, Jk, _ = MODEL.eval(x)
        return f, Jk
    if kind == "stiffness":
        f, Jk, _ = MODEL.eval(G_STIFF @ x)
        return f, Jk @ G_STIFF
    f, Jk, Ja = MODEL.eval(x[:12], x[12:] * np.radians(10.0), True)
    return f, np.hstack([Jk, Ja * np.radians(10.0)])


def pair(f, pairing):
    if pairing == "sorted":
        return np.arange(5)
    best, idx = np.inf, None
    for skip in range(6):
        ii = np.array([i for i in range(6) if i != skip])
        sse = np.sum((f[ii] - FMEAS) ** 2)
        if sse < best:
            best, idx = sse, ii
    return idx


def n_rate_params(kind):
    return {"rates": 12, "rates+angles": 12, "stiffness": 4}[kind]


def residual_and_jac(x, kind, pairing, w):
    f, J = freqs_and_jac(kind, x)
    idx = pair(f, pairing)
    r, Jr = f[idx] - FMEAS, J[idx]
    if w:
        nr = n_rate_params(kind)
        pr = np.concatenate([(np.exp(x[:nr]) - 1) / 0.1, x[nr:]])
        dpr = np.concatenate([np.exp(x[:nr]) / 0.1, np.ones(len(x) - nr)])
        r = np.concatenate([r, w * pr])
        Jr = np.vstack([Jr, np.diag(w * dpr)])
    return r, Jr


def bounds_for(kind, bounded):
    n = {"rates": 12, "rates+angles": 24, "stiffness": 4}[kind]
    if not bounded:
        return np.full(n, -np.inf), np.full(n, np.inf)
    hi = np.full(n, RATE_BOUND)
    if kind == "rates+angles":
        hi[12:] = ANG_BOUND
    return -hi, hi


def fit_one(x0, kind, pairing, w, bounded, lohi=None):
    lo, hi = bounds_for(kind, bounded) if lohi is None else lohi
    cache = {}

    def fun(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = residual_and_jac(x, kind, pairing, w)
        return cache[key][0]

    def jac(x):
        fun(x)
        return cache[x.tobytes()][1]

    # dogbox: converges in fewer evaluations than trf on these problems (checked: same optima)
    s = least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(lo, hi),
        method="dogbox",
        xtol=1e-10,
        ftol=1e-10,
        gtol=1e-10,
        max_nfev=400,
    )
    f, _ = freqs_and_jac(kind, s.x)
    idx = pair(f, pairing)
    rms = float(np.sqrt(np.mean((f[idx] - FMEAS) ** 2)))
    return dict(
        x=s.x, obj=float(2 * s.cost), rms=rms, f=f, idx=idx, nfev=s.nfev, status=int(s.status)
    )


def starts(kind, bounded, n, seed, lohi=None):
    rng = np.random.default_rng(seed)
    nx = {"rates": 12, "rates+angles": 24, "stiffness": 4}[kind]
    out = [np.zeros(nx)]
    for _ in range(n - 1):
        x = rng.uniform(np.log(0.25), np.log(4.0), nx)
        if kind == "rates+angles":
            x[12:] = rng.uniform(-ANG_BOUND, ANG_BOUND, 12)
        if bounded or lohi is not None:
            lo, hi = bounds_for(kind, True) if lohi is None else lohi
            x = np.clip(x, lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
        out.append(x)
    return out


def run_case(args):
    kind, bounded, w, pairing, n, seed = args[:6]
    lohi = args[6] if len(args) > 6 else None
    t0 = time.time()
    sols = [
        fit_one(x0, kind, pairing, w, bounded, lohi) for x0 in starts(kind, bounded, n, seed, lohi)
    ]
    return dict(
        kind=kind, bounded=bounded, w=w, pairing=pairing, sols=sols, t=time.time() - t0, lohi=lohi
    )


def best_of(case):
    return min(case["sols"], key=lambda s: s["obj"])


def distinct_minima(case, k=3, tol=1e-6):
    out = []
    for s in sorted(case["sols"], key=lambda s: s["obj"]):
        if all(abs(s["obj"] - o["obj"]) > tol + 1e-4 * o["obj"] for o in out):
            out.append(s)
        if len(out) >= k:
            break
    return out


# ----------------------------------------------------------------------------- reporting
def rate_changes(kind, x):
    """percent change of the 12 rates (and angle changes in deg)."""
    if kind == "stiffness":
        lk = G_STIFF @ x
        return 100 * (np.exp(lk) - 1), None
    lk = x[:12]
    ang = x[12:] * 10.0 if kind == "rates+angles" else None
    return 100 * (np.exp(lk) - 1), ang


def jac_analysis(kind, x, pairing):
    f, J = freqs_and_jac(kind, x)
    J5 = J[pair(f, pairing)]
    _U, s, Vt = np.linalg.svd(J5, full_matrices=True)
    rank = int(np.sum(s > 1e-6 * s[0]))
    Vr = Vt[:rank]
    resol = np.sum(Vr**2, axis=0)  # diag of the resolution matrix J^+ J
    return s, rank, resol, np.linalg.norm(J5, axis=0)


def param_names(kind):
    if kind == "stiffness":
        return [f"{m}.stiff" for m in range(1, 5)]
    if kind == "rates":
        return NAMES
    return NAMES + ANAMES


def summarise(case, verbose=True):
    kind, sols = case["kind"], case["sols"]
    objs = np.array([s["obj"] for s in sols])
    rmss = np.array([s["rms"] for s in sols])
    ib = int(np.argmin(objs))
    best = sols[ib]
    tol = 1e-6 + 1e-3 * best["obj"]
    n_at = int(np.sum(objs <= best["obj"] + tol))
    vals, counts = np.unique(np.round(rmss, 3), return_counts=True)
    spread = ", ".join(f"{v:.3f}x{c}" for v, c in list(zip(vals, counts, strict=False))[:8])
    if len(vals) > 8:
        spread += f", ... (max {rmss.max():.3f})"
    pct, ang = rate_changes(kind, best["x"])
    j = int(np.argmax(np.abs(pct)))
    s, rank, resol, _cn = jac_analysis(kind, best["x"], case["pairing"])
    names = param_names(kind)
    lab = (
        f"{kind:12s} bound={'yes' if case['bounded'] else 'no ':3s} "
        f"prior={case['w']:<6g} pairing={case['pairing']:7s}"
    )
    skipped = next(i + 1 for i in range(6) if i not in best["idx"])
    line = (
        f"{lab} RMS {best['rms']:.4f} Hz | largest rate change {NAMES[j]} {pct[j]:+.1f}%"
        + (
            f" | largest angle change {ANAMES[int(np.argmax(np.abs(ang)))]} "
            f"{ang[int(np.argmax(np.abs(ang)))]:+.1f} deg"
            if ang is not None
            else ""
        )
        + f" | skipped model mode {skipped} | starts at best {n_at}/{len(sols)} "
        f"| rank {rank}/{len(names)} ({case['t']:.1f}s)"
    )
    print(line)
    if verbose:
        print(f"    model f = {np.round(best['f'], 3)}")
        print(f"    RMS of local minima (value x count): {spread}")
        print(
            "    rate changes %: "
            + " ".join(f"{n}={p:+.0f}" for n, p in zip(NAMES, pct, strict=False))
        )
        if ang is not None:
            print(
                "    angle changes deg: "
                + " ".join(f"{n}={a:+.1f}" for n, a in zip(ANAMES, ang, strict=False))
            )
        print(f"    singular values of J (Hz per unit ln k / per 10 deg): {np.round(s, 4)}")
        order = np.argsort(resol)
        und = [f"{names[i]}({resol[i]:.2f})" for i in order if resol[i] < 0.1]
        best_det = [f"{names[i]}({resol[i]:.2f})" for i in order[::-1][:5]]
        print(
            f"    resolution diag (1 = fixed by the data alone, 0 = not at all): "
            f"best resolved {', '.join(best_det)}"
        )
        print(f"    poorly resolved (<0.10): {', '.join(und) if und else 'none'}")
    return dict(best=best, rank=rank, resol=resol, pct=pct, ang=ang, j=j, n_at=n_at, rmss=rmss)


def exact_family(case):
    """Across starts that fit exactly (RMS < 1e-6 Hz), range of every rate change."""
    ex = [s for s in case["sols"] if s["rms"] < 1e-6]
    if len(ex) < 2:
        return
    pct = np.array([rate_changes(case["kind"], s["x"])[0] for s in ex])
    print(
        f"    {len(ex)} starts fit EXACTLY (RMS < 1e-6 Hz); range of each rate change over "
        f"these exact fits (%):"
    )
    print(
        "     "
        + " ".join(
            f"{n}:[{a:+.0f},{b:+.0f}]"
            for n, a, b in zip(NAMES, pct.min(0), pct.max(0), strict=False)
        )
    )


# ----------------------------------------------------------------------------- main
def main():
    with contextlib.suppress(OSError):
        os.nice(10)
    T0 = time.time()
    np.set_printoptions(linewidth=150)
    print("=" * 100)
    print("1. Model check against the paper's Table 2 (own implementation)")
    f0, U0, _, _ = BASE.modes()
    print(f"   model    : {np.round(f0, 4)}")
    print(f"   paper T2 : {PAPER_T2}  (the issue quotes 16.45; the paper's OCR text says 16.46)")
    print(
        f"   model - paper: {np.round(f0 - PAPER_T2, 4)}  "
        f"max |diff| {np.max(np.abs(f0 - PAPER_T2)):.4f} Hz"
    )
    print(f"   model rounded to 0.01: {np.round(f0, 2)}")
    ref = np.array(P["reference"]["mode_shapes"])
    S = U0 / U0[np.argmax(np.abs(U0), axis=0), np.arange(6)]
    print(
        f"   mode shapes (largest component +1) vs Table 2: max |diff| {np.abs(S - ref).max():.4f}"
    )
    # analytic Jacobian vs finite differences
    h = 1e-6
    xa = np.random.default_rng(3).normal(0, 0.3, 24)
    fa, Ja = freqs_and_jac("rates+angles", xa)
    Jfd = np.array([(freqs_and_jac("rates+angles", xa + h * e)[0] - fa) / h for e in np.eye(24)]).T
    print(f"   analytic vs finite-difference df/dx, max abs diff: {np.abs(Ja - Jfd).max():.2e}")
    # input rounding Monte Carlo
    rng = np.random.default_rng(0)
    b, ms = P["body"], P["mounts"]
    for label, dang in (
        ("positions 0.5 mm, rates 0.5 N/m, mass/inertia 0.005", 0.0),
        ("same + angles +-0.5 deg", 0.5),
    ):
        F = []
        for _ in range(3000):
            J = np.array(b["inertia"], float)
            E = rng.uniform(-0.005, 0.005, (3, 3))
            E = np.triu(E) + np.triu(E, 1).T
            mdl = Rigid6(
                b["mass"] + rng.uniform(-0.005, 0.005),
                J + E,
                [np.array(m["position"]) + rng.uniform(-5e-4, 5e-4, 3) for m in ms],
                [np.array(m["stiffness"]) + rng.uniform(-0.5, 0.5, 3) for m in ms],
                [np.array(m["orientation"]) + rng.uniform(-dang, dang, 3) for m in ms],
            )
            F.append(mdl.freqs())
        F = np.array(F)
        ok = np.all(np.abs(np.round(F, 2) - PAPER_T2) < 1e-9, axis=1).mean()
        print(
            f"   input rounding ({label}): f ranges "
            + " ".join(f"[{a:.3f},{c:.3f}]" for a, c in zip(F.min(0), F.max(0), strict=False))
            + f"; samples printing all six Table-2 values: {100 * ok:.1f} %"
        )
    r0 = f0[:5] - FMEAS
    print(
        f"   nominal model vs Table 3 (sorted): residuals {np.round(r0, 3)}  "
        f"RMS {np.sqrt(np.mean(r0**2)):.4f} Hz"
    )
    _, _, _res0, cn0 = jac_analysis("rates", np.zeros(12), "sorted")
    print(
        "   sensitivity at nominal, column norms |df(1..5)/d ln k| (Hz): "
        + " ".join(f"{n}={c:.3f}" for n, c in zip(NAMES, cn0, strict=False))
    )

    # ------------------------------------------------------------------ all fits, one pool
    W_SCAN = (0.001, 0.003, 0.01, 0.015, 0.018, 0.02, 0.022, 0.025, 0.03, 0.05, 0.1)
    WS_SCAN = (0.0, 0.02, 0.05, 0.07, 0.08, 0.09, 0.1, 0.15)
    B_SCAN = (0.1, 0.2, 0.3, 0.4, 0.5, 0.9)
    jobs = []
    for kind in ("rates", "rates+angles", "stiffness"):
        for bounded in (False, True):
            for w in (0.0, W_SMALL):
                for pairing in ("sorted", "nearest"):
                    n = N_STARTS[kind] if w == 0 or kind == "stiffness" else N_STARTS[kind] // 2
                    jobs.append(("main", (kind, bounded, w, pairing, n, 1000 + len(jobs))))
    for w in W_SCAN:
        jobs.append(("wscan", ("rates", True, w, "sorted", 40, 7)))
    for w in WS_SCAN:
        jobs.append(("sscan", ("stiffness", True, w, "sorted", 40, 8)))
    for bb in B_SCAN:
        lohi = (np.full(12, np.log(1 - bb)), np.full(12, np.log(1 + bb)))
        jobs.append(("bscan", ("rates", True, 0.0, "sorted", 30, 11, lohi)))
    jobs.sort(
        key=lambda j: -(j[1][4] * (3 if j[1][0] == "rates+angles" else 1) * (2 if j[1][2] else 1))
    )  # long jobs first
    with Pool(2) as pool:
        outs = pool.map(run_case, [j[1] for j in jobs], chunksize=1)
    R = {}
    for (tag, _args), o in zip(jobs, outs, strict=False):
        R.setdefault(tag, []).append(o)

    print("=" * 100)
    print(
        f"2. Fits to Table 3 (starts without/with prior: rates {N_STARTS['rates']}/"
        f"{N_STARTS['rates'] // 2}, rates+angles {N_STARTS['rates+angles']}/"
        f"{N_STARTS['rates+angles'] // 2}, stiffness {N_STARTS['stiffness']}; "
        f"prior w={W_SMALL} Hz per 10 %/10 deg; bound rates 0.1-10x, angles +-30 deg)"
    )
    table = []
    order = {"rates": 0, "rates+angles": 1, "stiffness": 2}
    main_cases = sorted(
        R["main"], key=lambda r: (order[r["kind"]], r["bounded"], r["w"], r["pairing"] != "sorted")
    )
    for kind in ("rates", "rates+angles", "stiffness"):
        print("-" * 100)
        for res in [r for r in main_cases if r["kind"] == kind]:
            sm = summarise(res, verbose=True)
            if res["w"] == 0:
                exact_family(res)
            if kind == "stiffness" and res["w"] == 0:
                for s in distinct_minima(res, 3):
                    print(
                        f"    distinct minimum: RMS {s['rms']:.4f} Hz, stiffness changes % "
                        f"{np.round(100 * (np.exp(s['x']) - 1), 1)}, f {np.round(s['f'], 2)}"
                    )
            table.append((res, sm))

    # ------------------------------------------------------------------ prior scan
    print("=" * 100)
    print(
        "3. Prior weight trade-off (bound 0.1-10x, sorted pairing; prior residual "
        "w (k/k0-1)/0.1, w in Hz per 10 % change)"
    )
    print("   a) rates alone:")
    wrows = []
    for res in sorted(R["wscan"], key=lambda r: r["w"]):
        bs = best_of(res)
        pct, _ = rate_changes("rates", bs["x"])
        o = np.argsort(-np.abs(pct))
        wrows.append((res["w"], bs["rms"]))
        print(
            f"      w={res['w']:<6g} RMS {bs['rms']:.4f} Hz  "
            f"largest {NAMES[o[0]]} {pct[o[0]]:+.1f}%  "
            f"2nd {NAMES[o[1]]} {pct[o[1]]:+.1f}%  3rd {NAMES[o[2]]} {pct[o[2]]:+.1f}%"
        )
    ws, rs = np.array(wrows).T
    k = int(np.searchsorted(rs, 0.0193))
    wt = ws[k - 1] + (0.0193 - rs[k - 1]) * (ws[k] - ws[k - 1]) / (rs[k] - rs[k - 1])
    print(
        f"      -> RMS 0.0193 Hz (the tool's rates-alone figure) corresponds to w = {wt:.4f} "
        f"(linear interpolation in the scan)"
    )
    cal = run_many(
        [
            ("rates", True, wt, "sorted", 30, 21),
            ("rates+angles", True, wt, "sorted", 16, 22),
            ("stiffness", True, wt, "sorted", 30, 23),
        ]
    )
    for res in cal:
        bs = best_of(res)
        pct, ang = rate_changes(res["kind"], bs["x"])
        j = int(np.argmax(np.abs(pct)))
        extra = f", largest angle {np.max(np.abs(ang)):.1f} deg" if ang is not None else ""
        print(
            f"         with w={wt:.4f}: {res['kind']:12s} RMS {bs['rms']:.4f} Hz, largest "
            f"{NAMES[j]} {pct[j]:+.1f}%{extra}"
        )
    print("   b) stiffness alone (one factor per mount), best and second minimum:")
    for res in sorted(R["sscan"], key=lambda r: r["w"]):
        mins = distinct_minima(res, 2)
        txt = "; ".join(
            f"RMS {s['rms']:.4f} Hz, factors % {np.round(100 * (np.exp(s['x']) - 1), 0)}"
            for s in mins
        )
        print(f"      w={res['w']:<5g} {txt}")

    # ------------------------------------------------------------------ where 0.09 could come from
    print("=" * 100)
    print("4. Candidates for 'about 0.09 Hz with one rate changed ~90 %' (rates alone, sorted)")
    print("   a) ONE rate varied at a time (bound 0.1-10x), others nominal:")
    out = []
    for j in range(12):
        bestj = None
        for x0 in np.linspace(-2.2, 2.2, 9):

            def fun(p, j=j):
                x = np.zeros(12)
                x[j] = p[0]
                return MODEL.eval(x)[0][:5] - FMEAS

            s = least_squares(fun, [x0], bounds=([-RATE_BOUND], [RATE_BOUND]))
            if bestj is None or s.cost < bestj.cost:
                bestj = s
        out.append((np.sqrt(2 * bestj.cost / 5), j, 100 * (np.exp(bestj.x[0]) - 1)))
    for rms, j, p in sorted(out)[:4]:
        print(f"      {NAMES[j]:7s} {p:+6.1f}%  RMS {rms:.4f} Hz")
    print("   b) all 12 rates, symmetric box |k/k0 - 1| <= b, no prior (30 starts each):")
    for res in sorted(R["bscan"], key=lambda r: r["lohi"][1][0]):
        lo, hi = res["lohi"]
        bs = best_of(res)
        pct = 100 * (np.exp(bs["x"]) - 1)
        j = int(np.argmax(np.abs(pct)))
        nb = int(np.sum((bs["x"] <= lo + 1e-4) | (bs["x"] >= hi - 1e-4)))
        print(
            f"      b={np.exp(hi[0]) - 1:.1f}: RMS {bs['rms']:.4f} Hz, {nb} rates on the box, "
            f"largest {NAMES[j]} {pct[j]:+.1f}%"
        )
    print("   c) local minima of the 12-rate fit, bound 0.1-10x, no prior (section 2):")
    for res, _ in table:
        if res["kind"] == "rates" and res["bounded"] and res["w"] == 0:
            loc = sorted({round(s["rms"], 4) for s in res["sols"] if s["rms"] > 1e-4})
            frac = np.mean([s["rms"] < 1e-6 for s in res["sols"]])
            print(
                f"      pairing {res['pairing']}: {100 * frac:.0f} % of {len(res['sols'])} starts "
                f"reach RMS < 1e-6 Hz; the others stop at {loc[:12]} Hz"
            )
            for s in sorted(res["sols"], key=lambda s: s["rms"]):
                if 0.06 < s["rms"] < 0.13:
                    pct = 100 * (np.exp(s["x"]) - 1)
                    print(
                        f"        e.g. RMS {s['rms']:.4f}: rates at (within 5 % of) the bound: "
                        + ", ".join(
                            f"{NAMES[i]} {pct[i]:+.0f}%"
                            for i in range(12)
                            if abs(abs(s["x"][i]) - RATE_BOUND) < 0.05
                        )
                    )
                    break

    # ------------------------------------------------------------------ summary table
    print("=" * 100)
    print("5. Summary (best over starts)")
    print(
        f"   {'case':50s} {'RMS Hz':>8s} {'largest rate change':>22s} {'largest angle':>14s} "
        f"{'rank':>6s} {'skip':>5s}"
    )
    for res, sm in table:
        lab = (
            f"{res['kind']}, {'bounded' if res['bounded'] else 'unbounded'}, "
            f"{'prior' if res['w'] else 'no prior'}, {res['pairing']}"
        )
        ang = f"{np.max(np.abs(sm['ang'])):.1f} deg" if sm["ang"] is not None else "-"
        skip = next(i + 1 for i in range(6) if i not in sm["best"]["idx"])
        print(
            f"   {lab:50s} {sm['best']['rms']:8.4f} {NAMES[sm['j']]:>9s} "
            f"{sm['pct'][sm['j']]:+8.1f}%   "
            f"{ang:>12s}   {sm['rank']}/{len(param_names(res['kind']))}   {skip:>3d}"
        )
    print(f"total time {time.time() - T0:.1f} s")


def run_many(arglist):
    with Pool(2) as pool:
        return pool.map(run_case, arglist, chunksize=1)


if __name__ == "__main__":
    main()
