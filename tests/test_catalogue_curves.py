"""Catalogue parts with force-deflection curves (issue 24's last item, on issue 23's curves).

The independent side: every combination of the shipped synthetic catalogue on the example
(``transverse_progressive``) assembled here from the TOML data (SI by hand), its equilibria
solved by the hand Newton of ``tests/test_operating_point.py`` and its modes by
``scipy.linalg.eigh`` with the tangent rates there; the search's answer must be the least
objective among the combinations that pass.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import mountopt
from mountopt.analysis.operating_point import operating_point
from mountopt.errors import DesignError, InvalidSystemError, PlausibilityWarning, ProblemFileError
from mountopt.io.catalogue import read_catalogue, shipped_catalogues
from mountopt.io.problem_file import dumps_problem
from mountopt.model.catalogue import Catalogue, Part, synthetic_catalogue
from mountopt.model.curves import ForceDeflection
from mountopt.model.system import MOUNT_AXES
from mountopt.optimize import RedesignProblem, optimize
from mountopt.optimize.criterion import CLEARANCE_GUARD_HZ
from mountopt.optimize.curve_parts import equilibrium_residual

sys.path.insert(0, str(Path(__file__).parent))
from test_operating_point import hand_load, hand_mounts, hand_newton, hand_tangent_frequencies

EXAMPLE = "transverse_progressive"
PARTS = "transverse_parts"
IDLE_BAND = (13.5, 22.0)
RATES = {"rates": 0.6}  # parts of each kind for each mount (rods are 5x softer laterally)


@pytest.fixture(scope="module")
def example():
    return mountopt.load_problem(EXAMPLE)


@pytest.fixture(scope="module")
def parts():
    return read_catalogue(PARTS)


def example_data() -> dict:
    return tomllib.loads(mountopt.shipped_problems()[EXAMPLE].read_text(encoding="utf-8"))


def parts_data() -> list[dict]:
    """The shipped catalogue's parts in SI, converted here (mm, N/mm and N in the file)."""
    doc = tomllib.loads(shipped_catalogues()[PARTS].read_text(encoding="utf-8"))
    assert doc["units"] == {"stiffness": "N/mm", "length": "mm", "force": "N"}
    out = []
    for p in doc["parts"]:
        q = {k: p[k] for k in ("part", "price") if k in p}
        q["max_load"] = p.get("max_load", np.inf)
        q["rates"] = {a: 1e3 * p[a] for a in MOUNT_AXES if a in p}
        q["curve"] = {
            a: {"deflection": [1e-3 * d for d in c["deflection"]], "force": list(c["force"])}
            for a, c in p.get("curve", {}).items()
        }
        out.append(q)
    return out


def hand_enumeration(band, case, objective, bound=0.6, parts=None):
    """Every combination (one part per mount, each within ``bound`` of the mount's rates on
    every axis), checked by hand: equilibria under the weight (rated loads) and under
    ``case`` (modes, the band with the NLP's guard); ``objective`` is "price" or "size"
    (``S = sum E^2``, ``E`` the rates' relative changes in the documented unit of change,
    10 %). Returns ``{combo: value}`` of those
    that pass, and how many combinations there are."""
    data = example_data()
    parts = parts_data() if parts is None else parts
    base = [m for m in data["mounts"]]
    origin = mountopt.load_problem(EXAMPLE).rates  # the mounts' rates (curves' at origin)
    rates_of = [
        np.array(
            [
                p["rates"][a] if a in p["rates"] else ForceDeflection(**p["curve"][a]).origin_rate
                for a in MOUNT_AXES
            ]
        )
        for p in parts
    ]
    cases = {c["name"]: c for c in data["load_cases"]}
    gravity = {"gravity": True}
    candidates = [
        [i for i, k in enumerate(rates_of) if np.all(np.abs(k / origin[m] - 1) <= bound + 1e-12)]
        for m in range(len(base))
    ]
    passed = {}
    total = 0
    for combo in itertools.product(*candidates):
        total += 1
        mounts = []
        for m, i in zip(base, combo, strict=True):
            mounts.append(
                {
                    "position": m["position"],
                    "orientation": m["orientation"],
                    "stiffness": [parts[i]["rates"].get(a, 0.0) for a in MOUNT_AXES],
                    "curve": parts[i]["curve"],
                }
            )
        hand = hand_mounts({"body": data["body"], "mounts": mounts})
        x0 = hand_newton(hand, hand_load(data, gravity))
        loads_ok = True
        for (B, laws), i in zip(hand, combo, strict=True):
            force = laws[0][0]((B @ x0)[0])
            loads_ok &= abs(force) <= parts[i]["max_load"] * (1 + 1e-7)
        x = hand_newton(hand, hand_load(data, cases[case] if case else gravity))
        f = hand_tangent_frequencies(data, hand, x)
        lo, hi = band[0] - CLEARANCE_GUARD_HZ, band[1] + CLEARANCE_GUARD_HZ
        if not loads_ok or np.any((f > lo) & (f < hi)):
            continue
        if objective == "price":
            passed[combo] = sum(parts[i]["price"] for i in combo)
        else:
            passed[combo] = float(
                sum(np.sum(((rates_of[i] / origin[m] - 1) / 0.1) ** 2) for m, i in enumerate(combo))
            )
    return passed, total


# --- the catalogue file --------------------------------------------------------------------
def test_the_shipped_curve_catalogue_reads_in_si_with_the_curves_origin_rates(parts):
    assert parts.has_curves and parts.currency == "EUR" and len(parts) == 9
    pt1 = parts.part("PT-1")
    assert set(pt1.curve) == {"compression", "fore_aft"}
    assert pt1.curve["compression"].deflection[0] == pytest.approx(-0.0092)
    # on a curve axis the rate is the curve's tangent at the origin; the others as written
    assert pt1.stiffness[0] == pt1.curve["compression"].origin_rate
    assert pt1.stiffness[1] == 75e3
    assert parts.part("PT-6").curve is None and parts.part("PT-6").stiffness == (
        140e3,
        100e3,
        150e3,
    )
    # plain data both ways (a problem's JSON carries the catalogue to sweep workers)
    again = Catalogue.from_dict(json.loads(json.dumps(parts.to_dict())))
    assert again == parts


TOML_HEAD = """name = "bad"
[units]
length = "mm"
[[parts]]
part = "X-1"
lateral = 50.0
fore_aft = 50.0
"""


@pytest.mark.parametrize(
    ("curve", "key", "message"),
    [
        (
            "[parts.curve.compression]\ndeflection = [0.0, 4.0, 3.0]\nforce = [0.0, 400.0, 900.0]",
            "parts[0].curve.compression.deflection",
            "must be strictly increasing",
        ),
        (
            "[parts.curve.compression]\ndeflection = [1.0, 4.0]\nforce = [0.0, 400.0]",
            "parts[0].curve.compression.deflection",
            "must pass through the origin",
        ),
        (
            "[parts.curve.compression]\ndeflection = [0.0, 4.0]\nforce = [5.0, 400.0]",
            "parts[0].curve.compression.force",
            "must be 0 at deflection 0",
        ),
        (
            "[parts.curve.compresion]\ndeflection = [0.0, 4.0]\nforce = [0.0, 400.0]",
            "parts[0].curve.compresion",
            "unknown key; did you mean 'compression'?",
        ),
        (
            "[parts.curve.compression]\ndeflection = [0.0, 4.0]",
            "parts[0].curve.compression.force",
            "missing key",
        ),
        ('curve = "soft"', "parts[0].curve", "expected a table of axes"),
    ],
)
def test_a_bad_curve_is_one_line_naming_file_part_axis_and_problem(tmp_path, curve, key, message):
    path = tmp_path / "bad.toml"
    path.write_text(TOML_HEAD + curve + "\n", encoding="utf-8")
    with pytest.raises(ProblemFileError) as info:
        read_catalogue(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(str(path)) and key in text and message in text


def test_a_rate_missing_on_an_axis_without_a_curve_is_named(tmp_path):
    path = tmp_path / "bad.toml"
    body = "[parts.curve.compression]\ndeflection = [0.0, 4.0]\nforce = [0.0, 400.0]\n"
    path.write_text(TOML_HEAD.replace("fore_aft = 50.0\n", "") + body, encoding="utf-8")
    with pytest.raises(ProblemFileError, match=r"parts\[0\]\.fore_aft: missing key"):
        read_catalogue(path)
    # a compression rate is not needed: its curve gives it (100 N/mm at the origin)
    path.write_text(TOML_HEAD + body, encoding="utf-8")
    assert read_catalogue(path).parts[0].stiffness[0] == pytest.approx(1e5)


def test_a_rate_that_differs_from_its_curve_is_replaced_with_a_warning(tmp_path):
    path = tmp_path / "warn.toml"
    body = "compression = 80.0\n[parts.curve.compression]\ndeflection = [0.0, 4.0]\n"
    body += "force = [0.0, 400.0]\n"
    path.write_text(TOML_HEAD.replace('length = "mm"', 'length = "mm"\nstiffness = "N/mm"') + body)
    with pytest.warns(PlausibilityWarning, match=r"parts\[0\]\.compression: the rate is its curve"):
        c = read_catalogue(path)
    assert c.parts[0].stiffness[0] == pytest.approx(1e5)


def test_a_csv_catalogue_refuses_a_curve_column_pointing_to_toml(tmp_path):
    path = tmp_path / "parts.csv"
    path.write_text("part,compression,lateral,fore_aft,curve\nA,1e5,5e4,5e4,soft.toml\n")
    with pytest.raises(ProblemFileError) as info:
        read_catalogue(path)
    text = str(info.value)
    assert "\n" not in text and "curve" in text and "TOML catalogue" in text
    assert "[parts.curve.compression]" in text


def test_a_part_s_curve_is_validated_in_the_model_too():
    with pytest.raises(InvalidSystemError, match=r"part\.curve\.vertical: unknown"):
        Part("X", (1e5, 1e5, 1e5), curve={"vertical": {"deflection": [0, 1], "force": [0, 1]}})


# --- hostile catalogues (a review's findings: each was a traceback, a silent acceptance or
# another cause's message before its fix) ---------------------------------------------------
@pytest.mark.parametrize(
    ("deflection", "force", "key", "message"),
    [
        # mm read as 1e-300 mm: slopes of 1e305 N/m, and scipy's PCHIP overflows inside
        (
            "[-4e-300, 0.0, 4e-300, 8e-300]",
            "[-400.0, 0.0, 400.0, 1000.0]",
            "deflection",
            "not finite",
        ),
        ("[-1.0, 0.0, 1.0]", "[-1e306, 0.0, 1e306]", "force", "not a finite positive"),
        ("[-1.0, 0.0, 1e300]", "[-1.0, 0.0, 1e300]", "deflection", "not finite"),
    ],
)
def test_a_curve_that_overflows_floating_point_is_one_line_not_a_traceback(
    tmp_path, cli, deflection, force, key, message
):
    """Tables whose slopes or interpolant overflow (a wrong unit, a typo in an exponent)
    were a ValueError traceback from scipy or a NaN end slope accepted; now the curve's key,
    in the model and in the file, without a numpy warning on the way."""
    path = tmp_path / "huge.toml"
    curve = f"[parts.curve.compression]\ndeflection = {deflection}\nforce = {force}\n"
    path.write_text(TOML_HEAD + curve, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ProblemFileError) as info:
            read_catalogue(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"{path}:")
    assert f"parts[0].curve.compression.{key}" in text and message in text
    res = cli(
        "optimize", EXAMPLE, "--catalogue", path, "--objective", "price", "--band", "13.5", "22"
    )
    assert res.code == 2 and res.err.count("\n") == 1 and "Traceback" not in res.err
    assert f"parts[0].curve.compression.{key}" in res.err


@pytest.mark.parametrize(
    ("given", "message"),
    [('"soft"', "expected a number, got 'soft'"), ("nan", "must be finite"),
     ("-80.0", "must not be negative"), ("true", "expected a number, got True")],
)  # fmt: skip
def test_a_rate_on_a_curve_axis_that_is_not_a_rate_is_refused(tmp_path, given, message):
    """The curve replaces a rate given on its axis - a number that differs, with a warning -
    but a word, NaN or a negative rate was dropped silently (or with that warning): now
    refused as on an axis without a curve, naming the part's key and line (a problem file's
    mount alike)."""
    path = tmp_path / "bad.toml"
    body = f"compression = {given}\n[parts.curve.compression]\ndeflection = [0.0, 4.0]\n"
    path.write_text(TOML_HEAD + body + "force = [0.0, 400.0]\n", encoding="utf-8")
    with pytest.raises(ProblemFileError) as info:
        read_catalogue(path)
    assert str(info.value).startswith(f"{path}:8: parts[0].compression: {message}")
    problem = mountopt.shipped_problems()[EXAMPLE].read_text(encoding="utf-8")
    first = "stiffness = [130000.0,"
    assert first in problem
    bad = tmp_path / "bad_problem.toml"
    bad.write_text(problem.replace(first, f"stiffness = [{given},", 1), encoding="utf-8")
    with pytest.raises(ProblemFileError, match=r"mounts\[0\]\.stiffness\[0\].*" + message[:12]):
        mountopt.load_problem(bad)


def test_a_part_name_is_stripped_as_in_a_csv(tmp_path):
    """``"X-1 "`` and ``"X-1"`` were two parts in a TOML catalogue (one in a CSV, which strips
    its cells) that every report shows alike: now the same part, listed twice."""
    path = tmp_path / "names.toml"
    twice = TOML_HEAD.replace('"X-1"', '"X-1 "') + "compression = 100.0\n"
    twice += '[[parts]]\npart = "X-1"\ncompression = 90.0\nlateral = 50.0\nfore_aft = 50.0\n'
    path.write_text(twice, encoding="utf-8")
    with pytest.raises(ProblemFileError, match=r"names\.toml:10: part: part 'X-1' is listed twice"):
        read_catalogue(path)
    path.write_text(TOML_HEAD.replace('"X-1"', '" X-1  "') + "compression = 100.0\n")
    assert read_catalogue(path).names == ("X-1",)


def test_a_catalogue_with_a_byte_order_mark_says_so_as_a_problem_file_does(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + (TOML_HEAD + "compression = 100.0\n").encode())
    with pytest.raises(ProblemFileError, match="byte-order mark"):
        read_catalogue(path)


def test_a_bad_part_in_a_catalogue_s_data_names_its_index():
    """``Catalogue.from_dict`` (a problem's JSON round trip) named ``part.curve...``, not
    which part."""
    good = {"name": "A", "stiffness": [1e5, 1e5, 1e5]}
    bad = {"name": "B", "stiffness": [1e5, 1e5, 1e5]}
    bad["curve"] = {"lateral": {"deflection": [0.0, 0.001], "force": [0.0, -1.0]}}
    with pytest.raises(InvalidSystemError, match=r"^parts\[1\]\.curve\.lateral\.force: must be"):
        Catalogue.from_dict({"parts": [good, bad]})


def test_price_without_every_price_names_the_part_with_curves_too(example, parts):
    """With curves the curve search's refusal came first and blamed the physics ("no bound
    without physics"); the cause is a part without a price, which the price variant names."""
    unpriced = Catalogue(
        tuple(dataclasses.replace(p, price=None) if p.name == "TR-2" else p for p in parts.parts)
    )
    with pytest.raises(DesignError, match=r"part TR-2 of catalogue has no price"):
        RedesignProblem(example, IDLE_BAND, variant="price", catalogue=unpriced, bounds=RATES)


# --- the search: exact leaves, against a hand enumeration ----------------------------------------
@pytest.mark.parametrize(
    ("variant", "band", "case", "objective"),
    [
        ("price", IDLE_BAND, "idle_torque", "price"),
        ("clear-band", IDLE_BAND, "idle_torque", "size"),
        ("price", (7.0, 9.0), None, "price"),
    ],
)
def test_the_search_is_the_optimum_of_a_hand_enumeration(
    example, parts, variant, band, case, objective
):
    """Fixed geometry, curve parts: the answer (proven) is the least objective among the
    combinations that pass the hand check (Newton and eigh written in the tests)."""
    r = optimize(
        example, band, variant=variant, catalogue=parts, bounds=RATES, operating_point=case
    )
    facts = r.facts.extra["catalogue"]
    passed, total = hand_enumeration(band, case, objective)
    assert facts["combinations"] == total
    assert passed, "the case must have a feasible combination to be a test"
    best = min(passed.values())
    assert r.success and facts["certificate"] == "proven" and facts["gap"] == 0.0
    assert r.penalties.objective == pytest.approx(best, rel=1e-9, abs=1e-12)
    chosen = tuple(parts.index(r.to_dict()["catalogue"][m]) for m in example.mount_names)
    assert chosen in passed and passed[chosen] == pytest.approx(best, rel=1e-9, abs=1e-12)
    # the module's own enumeration (every combination evaluated exactly) agrees
    assert facts["enumeration"]["agrees"] and facts["enumeration"]["checked"] == total
    assert facts["enumeration"]["screened_feasible"] == len(passed)
    assert facts["exact"]["evaluated"] <= total and facts["nlp_solves"] == 0
    assert facts["exact"]["largest_equilibrium_residual"] < 1e-8
    assert "no NLP" in r.message and "proven optimal" in r.message


def test_the_leaf_is_checked_independently(example, parts):
    """The chosen design: its equilibrium by the hand Newton (the residual of the module's
    equilibrium recomputed from the curves), its modes by eigh with the tangent rates."""
    r = optimize(
        example,
        IDLE_BAND,
        variant="price",
        catalogue=parts,
        bounds=RATES,
        operating_point="idle_torque",
    )
    final = r.final
    for m, name in zip(final.mounts, r.to_dict()["catalogue"].values(), strict=True):
        part = parts.part(name)
        assert m.part == name and m.stiffness == part.stiffness
        assert (m.curve or None) == (part.curve or None)  # the part's own curve, not scaled
    op = operating_point(final, "idle_torque")
    assert equilibrium_residual(final, op.static) < 1e-10
    data = dumps_problem(final)
    doc = tomllib.loads(data)
    hand = hand_mounts(doc)
    idle = next(c for c in doc["load_cases"] if c["name"] == "idle_torque")
    x = hand_newton(hand, hand_load(doc, idle))
    np.testing.assert_allclose(op.static.displacement, x, rtol=1e-7, atol=1e-12)
    f = hand_tangent_frequencies(doc, hand, x)
    np.testing.assert_allclose(r.design.frequencies_hz, f, rtol=1e-7)
    # the design's second eigensolve (scipy's generalised driver) agrees with the check's
    assert r.design.frequency_check_error_hz < 1e-9 * f.max()
    # a perturbed displacement is not an equilibrium: the residual check can fail
    moved = type(op.static)(final, op.static.load, op.static.displacement * 1.01, "moved")
    assert equilibrium_residual(final, moved) > 1e-4


def test_the_written_file_reloads_to_the_same_modes(example, parts, tmp_path, cli):
    """``--out``: each mount with its part's name and curves; analysed again at the
    operating point it gives the result's frequencies."""
    out = tmp_path / "chosen.toml"
    res = cli(
        "optimize", EXAMPLE, "--catalogue", PARTS, "--objective", "price",
        "--band", "13.5", "22", "--at", "idle_torque", "--bound", "rates=0.6",
        "--out", out, "--json",
    )  # fmt: skip
    assert res.code == 0, res.err
    d = json.loads(res.out)
    assert d["success"] and d["gap"] == 0.0 and set(d["catalogue"]) == set(example.mount_names)
    text = out.read_text(encoding="utf-8")
    assert text.count('part = "') == 3 and "[mounts.curve.compression]" in text
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the written rates are the curves' (no warning)
        again = mountopt.load_problem(out)
    for m in again.mounts:
        part = parts.part(d["catalogue"][m.name])
        assert m.part == part.name
        assert set(m.curve or {}) == set(part.curve or {})
        for axis, c in (part.curve or {}).items():
            np.testing.assert_allclose(m.curve[axis].force, c.force, rtol=1e-11)
            np.testing.assert_allclose(m.curve[axis].deflection, c.deflection, rtol=1e-11)
    res = cli("analyze", out, "--at", "idle_torque", "--json")
    assert res.code == 0, res.err
    f = json.loads(res.out)["frequencies_hz"]
    np.testing.assert_allclose(f, d["frequencies_hz"], rtol=1e-9)


def test_a_mount_s_curve_is_replaced_by_a_linear_part(example):
    """Linear parts on the example's curved mounts: each chosen mount takes the part's force
    law (linear), the others keep their curves, and the operating point is still solved."""
    linear = synthetic_catalogue(example, 6, seed=3)
    r = optimize(example, (13.5, 22.0), variant="price", catalogue=linear, mounts=["engine"])
    assert r.facts.extra["catalogue"]["certificate"] == "proven"
    engine, transmission, rod = r.final.mounts
    assert engine.curve is None and engine.part is not None
    assert transmission.curve == example.mounts[1].curve and rod.curve == example.mounts[2].curve


def test_continuous_groups_with_curve_parts_are_refused_in_one_line(example, parts):
    with pytest.raises(DesignError) as info:
        RedesignProblem(example, IDLE_BAND, variant="price", catalogue=parts, vary=["position"])
    text = str(info.value)
    assert "\n" not in text and "continuous position" in text
    assert "each part moves the equilibrium" in text and "fix the geometry" in text


def test_cli_refuses_free_angles_with_curve_parts(cli):
    res = cli(
        "optimize", EXAMPLE, "--catalogue", PARTS, "--objective", "price",
        "--band", "13.5", "22", "--vary", "orientation",
    )  # fmt: skip
    assert res.code == 2 and res.err.count("\n") == 1 and "Traceback" not in res.err
    assert "continuous orientation" in res.err


def test_a_curve_catalogue_problem_round_trips(example, parts):
    p = RedesignProblem(example, IDLE_BAND, variant="price", catalogue=parts, bounds=RATES)
    again = RedesignProblem.from_dict(json.loads(json.dumps(p.to_dict())))
    assert again.catalogue == parts and again.catalogue_layout.nonlinear


def test_the_penalty_s_bound_is_a_bound_and_the_search_still_finds_the_optimum(example, parts):
    """The paper's ``a F + b S``: without physics only ``b S`` bounds a node (``F >= 0``), so
    a leaf's value is above its screening bound; the search keeps evaluating until the next
    bound reaches the best found, and its answer is the enumeration's (every combination
    evaluated, in no order)."""
    r = optimize(
        example,
        IDLE_BAND,
        variant="penalty",
        catalogue=parts,
        bounds=RATES,
        operating_point="idle_torque",
        weights=(1.0, 0.01),
    )
    facts = r.facts.extra["catalogue"]
    enum = facts["enumeration"]
    assert facts["certificate"] == "proven" and enum["checked"] == facts["combinations"]
    assert enum["agrees"] and r.penalties.objective == pytest.approx(enum["objective"], rel=1e-12)
    assert r.penalties.F > 0  # the band is not cleared at the optimum of these weights: a F counts
    assert r.penalties.objective == pytest.approx(r.penalties.P, rel=1e-12)


def random_parts(seed: int, n: int = 4) -> tuple[Catalogue, list[dict]]:
    """A seeded catalogue from the example's own curves: per part one mount's curves with
    the forces times a factor in 0.6-1.6 and the deflections stretched by one in 0.7-1.4
    (another shape, not a scaled copy), other rates times 0.7-1.4, a random price and rated
    load; as parts and as SI data for the hand side."""
    rng = np.random.default_rng(seed)
    data = example_data()
    built, plain = [], []
    for i in range(n * len(data["mounts"])):
        m = data["mounts"][i % len(data["mounts"])]
        s, t = rng.uniform(0.6, 1.6), rng.uniform(0.7, 1.4)
        curve = {
            a: {
                "deflection": [t * d for d in c["deflection"]],
                "force": [s * f for f in c["force"]],
            }
            for a, c in m["curve"].items()
        }
        rates = {
            a: float(m["stiffness"][k] * rng.uniform(0.7, 1.4))
            for k, a in enumerate(MOUNT_AXES)
            if a not in curve
        }
        price = float(round(rng.uniform(10, 30), 2))
        max_load = float(rng.uniform(500, 1500)) if i % 3 != 2 else np.inf
        stiffness = [rates.get(a, 1.0) for a in MOUNT_AXES]
        built.append(
            Part(
                f"R-{i + 1}",
                tuple(stiffness),
                price=price,
                max_load=None if np.isinf(max_load) else max_load,
                curve=curve,
            )
        )
        plain.append(
            {
                "part": f"R-{i + 1}",
                "price": price,
                "max_load": max_load,
                "rates": rates,
                "curve": curve,
            }
        )
    return Catalogue(tuple(built), name=f"random-{seed}", currency="EUR"), plain


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_curve_catalogues_against_the_hand_enumeration(example, seed):
    """Seeded curve catalogues, price under the idle band at the idle operating point: the
    proven answer is the hand enumeration's cheapest passing combination, or none."""
    catalogue, plain = random_parts(seed)
    r = optimize(
        example,
        IDLE_BAND,
        variant="price",
        catalogue=catalogue,
        bounds=RATES,
        operating_point="idle_torque",
    )
    facts = r.facts.extra["catalogue"]
    passed, total = hand_enumeration(IDLE_BAND, "idle_torque", "price", parts=plain)
    assert facts["combinations"] == total and facts["certificate"] == "proven"
    assert facts["enumeration"]["screened_feasible"] == len(passed)
    if not passed:
        assert not r.success and facts["objective"] is None
        return
    assert r.success and r.penalties.objective == pytest.approx(min(passed.values()), rel=1e-12)
    chosen = tuple(catalogue.index(r.to_dict()["catalogue"][m]) for m in example.mount_names)
    assert chosen in passed


def sized_parts(parts: Catalogue, sizes=(0.85, 0.95, 1.05, 1.15)) -> Catalogue:
    """Each shipped part in several sizes (forces, rates, price and rated load times each):
    5,060 combinations within the example's bounds, more than a node screens whole."""
    out = []
    for p in parts.parts:
        for k in sizes:
            curve = {
                a: ForceDeflection(c.deflection, tuple(k * f for f in c.force))
                for a, c in (p.curve or {}).items()
            }
            out.append(
                Part(
                    f"{p.name}x{k:g}",
                    tuple(k * r for r in p.stiffness),
                    price=round(p.price * k, 2),
                    max_load=None if p.max_load is None else k * p.max_load,
                    curve=curve or None,
                )
            )
    return Catalogue(tuple(out), name="sized", currency="EUR")


def test_a_curve_search_stopped_at_the_node_limit_with_nothing_found_is_not_infeasible(
    example, parts
):
    """Stopped at ``max_nodes`` before any leaf (5,060 combinations: no enumeration closes
    it), the search said ``infeasible: no combination of parts meets every criterion`` and
    blamed NLP relaxations that never ran; the same catalogue has a feasible set. Now
    ``gap_not_reached`` (not a success, nothing written), saying it is not a proof."""
    sized = sized_parts(parts)
    kw = dict(variant="price", catalogue=sized, bounds=RATES, operating_point="idle_torque")
    short = optimize(example, IDLE_BAND, max_nodes=1, **kw)
    facts = short.facts.extra["catalogue"]
    assert facts["combinations"] > 4096 and facts["node_limit"] and facts["enumeration"] is None
    assert short.status == "gap_not_reached" and not short.success
    assert "not a proof" in short.message and "node limit" in short.message
    assert "no combination of parts meets every criterion" not in short.message
    assert "NLP relaxations" not in short.message
    full = optimize(example, IDLE_BAND, **kw)
    assert full.success and full.facts.extra["catalogue"]["certificate"] == "proven"


def test_no_passing_combination_is_proven_infeasible_and_not_written(cli, tmp_path):
    out = tmp_path / "none.toml"
    res = cli(
        "optimize", EXAMPLE, "--catalogue", PARTS, "--objective", "price",
        "--band", "2", "30", "--bound", "rates=0.6", "--out", out,
    )  # fmt: skip
    assert res.code == 1 and not out.exists()
    assert "no combination of parts meets every criterion" in res.out
    assert "no combination of the 108 meets every criterion (proven" in res.out
