"""Catalogue selection (issue 24): choose each mount from a supplier's parts, proven optimal.

Every answer is checked independently: the fixed-geometry answers against an enumeration of
every combination written here (batched frequencies through ``analysis.batch``, batched
statics through ``model.assembly``, not the search's own linear-in-the-rates form), the
proven frequency bounds of a box against random designs inside it, and every written design
against a plain analysis of the file.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

import mountopt
from mountopt.errors import DesignError, ProblemFileError
from mountopt.io.catalogue import read_catalogue
from mountopt.model.catalogue import Catalogue, Part, synthetic_catalogue
from mountopt.optimize import RedesignProblem, optimize
from mountopt.optimize.box import DesignBox
from mountopt.optimize.criterion import CLEARANCE_GUARD_HZ

V6_BAND = (9.0, 13.5)
GENSET_BAND = (17.7, 35.0)
PAIRS = ["1_left=2_right", "3_left=4_right", "5_left=6_right", "7_left=8_right"]


@pytest.fixture(scope="module")
def v6_parts(v6):
    """The V-6's 12 synthetic parts (seed 1): every one a candidate for every mount."""
    return synthetic_catalogue(v6, 12, seed=1, rated_deflection_m=(0.003, 0.008))


def independent_enumeration(system, catalogue, band, groups):
    """Every combination's price, band clearance (with the NLP's guard) and rated loads,
    assembled here; ``groups`` are lists of mount indices sharing a part."""
    from mountopt.analysis.batch import frequencies_batch
    from mountopt.model.assembly import mount_deflections, stiffness_matrix

    n = len(catalogue)
    combos = np.array(list(itertools.product(range(n), repeat=len(groups))))
    rates = np.broadcast_to(system.rates, (len(combos), *system.rates.shape)).copy()
    for g, mounts in enumerate(groups):
        for m in mounts:
            rates[:, m] = catalogue.rates[combos[:, g]]
    f = frequencies_batch(system, rates=rates)
    lo, hi = band[0] - CLEARANCE_GUARD_HZ, band[1] + CLEARANCE_GUARD_HZ
    clear = ~np.any((f > lo) & (f < hi), axis=1)
    K = stiffness_matrix(
        [np.broadcast_to(p, (len(combos), 3)) for p in system.positions],
        [rates[:, i] for i in range(len(system.mounts))],
        [np.broadcast_to(a, (len(combos), 3)) for a in system.orientations],
        system.body.cg,
    )
    weight = system.static_loads()["gravity"]
    x = np.linalg.solve(K, np.broadcast_to(weight, (len(combos), 6))[..., None])[..., 0]
    loads_ok = np.ones(len(combos), dtype=bool)
    arms = mount_deflections(system.positions, system.orientations, np.eye(6), system.body.cg)
    for g, mounts in enumerate(groups):
        limit = catalogue.max_loads[combos[:, g]]
        for m in mounts:
            load = np.abs(rates[:, m, 0] * (x @ np.asarray(arms[m])[0]))
            loads_ok &= load <= limit * (1 + 1e-7)
    price = sum(len(mounts) * catalogue.prices[combos[:, g]] for g, mounts in enumerate(groups))
    return combos, clear & loads_ok, price


# --- catalogue files ---------------------------------------------------------------------------
CSV = """# a comment line: synthetic parts
part, compression [N/mm], lateral [N/mm], fore_aft [N/mm], loss_factor, price [EUR], max_load [kN]
A-1, 220, 60, 60, 0.1, 18.40, 0.9
A-2, 300, 80, 75, , 21.00, 1.2
B-7, 150, 150, 40, 0.12, 15.5,
"""
TOML = """name = "mini"
currency = "EUR"
[units]
stiffness = "N/mm"
force = "kN"

[[parts]]
part = "A-1"
compression = 220
lateral = 60
fore_aft = 60
loss_factor = 0.1
price = 18.40
max_load = 0.9

[[parts]]
part = "A-2"
compression = 300
lateral = 80
fore_aft = 75
price = 21.0
max_load = 1.2

[[parts]]
name = "B-7"
kc = 150
kl = 150
kf = 40
loss_factor = 0.12
price = 15.5
"""


def test_a_catalogue_from_csv_toml_and_excel_with_units(tmp_path):
    csv = tmp_path / "parts.csv"
    csv.write_text(CSV)
    toml = tmp_path / "parts.toml"
    toml.write_text(TOML)
    a, b = read_catalogue(csv), read_catalogue(toml)
    assert a.parts == b.parts and a.currency == b.currency == "EUR"
    assert a.parts[0].stiffness == (220000.0, 60000.0, 60000.0)
    assert a.parts[0].max_load == 900.0 and a.parts[2].max_load is None
    assert a.parts[1].loss_factor is None and a.parts[2].loss_factor == (0.12, 0.12, 0.12)
    openpyxl = pytest.importorskip("openpyxl", reason="the [excel] extra")
    book = openpyxl.Workbook()
    sheet = book.active
    lines = [line for line in CSV.splitlines() if line and not line.startswith("#")]
    for line in lines:
        cells = [c.strip() for c in line.split(",")]
        sheet.append([c if i == 0 or not c else (float(c) if c[0].isdigit() else c)
                      for i, c in enumerate(cells)])  # fmt: skip
    book.save(tmp_path / "parts.xlsx")
    assert read_catalogue(tmp_path / "parts.xlsx").parts == a.parts


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("A-2, 300", "A-2, abc"), "parts.csv:4: compression [N/mm]: expected a number, got 'abc'"),
        (("A-2, 300", "A-2, -300"), "parts.csv:4: compression [N/mm]: must be a positive rate"),
        (("B-7, 150, 150", "B-7, 150, 0"), "parts.csv:5: lateral [N/mm]: must be a positive rate"),
        (("21.00", "-2"), "parts.csv:4: price [EUR]: must be not negative, got -2"),
        (("B-7", "A-1"), "parts.csv:5: part: part 'A-1' is listed twice (also parts[0])"),
        (
            ("max_load [kN]", "max_lod [kN]"),
            "parts.csv: max_lod [kN]: unknown column; did you mean",
        ),
        (("max_load [kN]", "max_load [kg]"), "parts.csv: max_load [kg]: 'kg' is not a force"),
        ((", lateral [N/mm]", ""), "parts.csv: missing columns lateral"),
        # a dropped last cell took the part's max_load (and its load check) away, silently
        (("15.5,\n", "15.5\n"), "parts.csv:5: 6 cells, the header has 7"),
    ],
)
def test_a_bad_row_is_one_line_naming_file_row_and_column(tmp_path, change, message):
    text = CSV.replace(*change, 1)
    if change[0] == ", lateral [N/mm]":  # the lateral column left out of every row too
        text = "\n".join(
            ",".join(c for i, c in enumerate(line.split(",")) if i != 2) if line and line[0] != "#"
            else line for line in CSV.splitlines()
        )  # fmt: skip
    path = tmp_path / "parts.csv"
    path.write_text(text)
    with pytest.raises(ProblemFileError) as info:
        read_catalogue(path)
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(str(tmp_path / message.split(":")[0]))
    assert message.split(":", 1)[1].strip() in str(info.value)


def test_a_bad_toml_key_names_its_line(tmp_path):
    path = tmp_path / "parts.toml"
    path.write_text(TOML.replace("price = 21.0", "prize = 21.0"))
    with pytest.raises(
        ProblemFileError,
        match=r"parts.toml:21: parts\[1\].prize: unknown key; did you mean 'price'",
    ):
        read_catalogue(path)
    path.write_text(TOML.replace("kl = 150", "kl = -150"))
    with pytest.raises(ProblemFileError, match=r"parts\[2\].lateral: must be a positive rate"):
        read_catalogue(path)
    with pytest.raises(
        ProblemFileError, match="no such file or shipped catalogue; did you mean 'genset_parts'"
    ):
        read_catalogue("genset_part")


def test_the_shipped_catalogue_is_the_synthetic_one_it_says_it_is():
    """problems/genset_parts.csv says it is synthetic and how it was made: it is."""
    shipped = read_catalogue("genset_parts")
    made = synthetic_catalogue(
        mountopt.load_problem("genset_eight_mounts"), 20, seed=1, softest=0.25,
        stiffest=1.5, prefix="RM",
    )  # fmt: skip
    assert len(shipped) == 20 and shipped.currency == "EUR"
    assert shipped.names == made.names
    np.testing.assert_allclose(shipped.rates, made.rates, rtol=1e-12)
    np.testing.assert_allclose(shipped.prices, made.prices, rtol=1e-12)
    np.testing.assert_allclose(shipped.max_loads, made.max_loads, rtol=1e-12)
    assert all(p.loss_factor == (0.12, 0.12, 0.12) for p in shipped.parts)
    assert "SYNTHETIC" in mountopt.io.catalogue.find_catalogue("genset_parts").read_text()


# --- what a box proves ---------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(seed=hs.integers(0, 2**31), support=hs.booleans())
def test_a_box_s_corner_frequencies_bound_every_design_in_it(seed, support):
    """The proof's premise: with the geometry fixed, each sorted frequency of any design in a
    box of rates lies between those of its two extreme corners (supports in series too)."""
    from mountopt.analysis.batch import frequencies_batch

    rng = np.random.default_rng(seed)
    v6 = mountopt.load_problem("v6_diesel")
    if support:
        v6 = v6.replace(
            mounts=tuple(m.replace(support_stiffness=(4e5, 6e5, 3e5)) for m in v6.mounts)
        )
    lo = v6.rates * rng.uniform(0.3, 1.0, size=v6.rates.shape)
    hi = lo * rng.uniform(1.0, 4.0, size=v6.rates.shape)
    inside = lo + (hi - lo) * rng.uniform(size=(500, *lo.shape))
    f = frequencies_batch(v6, rates=np.concatenate([[lo], [hi], inside]))
    assert np.all(f[2:] >= f[0] * (1 - 1e-12)) and np.all(f[2:] <= f[1] * (1 + 1e-12))


def test_the_hooks_on_a_point_are_the_design_s_own_check(v6):
    """On a box that is one design with its frequencies, a bound is its value and a proof of
    infeasibility is its check (the band with the NLP's guard)."""
    from mountopt.optimize.penalties import band_penalty, size_penalty

    E = np.array([[0.5, -1.0, 2.0]])
    f = np.array([[4.0, 6.0, 8.99, 9.0005, 13.6, 16.0]])
    box = DesignBox(E, E, f, f)
    p = RedesignProblem(v6, V6_BAND, variant="penalty", vary=["orientation"], deadband=0.2)
    expected = band_penalty(f[0], *V6_BAND) + 0.01 * size_penalty(E[0], 0.2)
    assert p.variant_impl.objective_bound(p, box)[0] == pytest.approx(expected, rel=1e-12)
    c = RedesignProblem(v6, V6_BAND, variant="clear-band", vary=["orientation"])
    assert c.variant_impl.objective_bound(c, box)[0] == pytest.approx(float(np.sum(E**2)))
    band = c.criteria[0]
    assert band.infeasible_within(box, c.parameter_values()).tolist() == [True]  # 9.0005: guard
    f_ok = f.copy()
    f_ok[0, 3] = 8.998
    assert band.infeasible_within(DesignBox(E, E, f_ok, f_ok), c.parameter_values()).tolist() == [
        False
    ]
    # a box: a mode whose whole range is inside the band proves it; one that reaches out, not
    wide = DesignBox(E - 1, E + 1, f_ok - 0.5, f_ok + 0.5)
    assert band.infeasible_within(wide, c.parameter_values()).tolist() == [False]
    assert DesignBox(E - 1, E + 1).change_bound().tolist() == [1.0]


@settings(max_examples=20, deadline=None)
@given(seed=hs.integers(0, 2**31), sep=hs.floats(0.2, 4.0))
def test_a_separation_proven_impossible_over_a_box_holds_for_every_design_in_it(seed, sep):
    """A box proven to break --min-separation holds no design that meets it: adjacent modes
    of any design in the box are at most f_upper[k + 1] - f_lower[k] apart."""
    from mountopt.analysis.batch import frequencies_batch
    from mountopt.criteria import MinSeparation

    rng = np.random.default_rng(seed)
    v6 = mountopt.load_problem("v6_diesel")
    lo = v6.rates * rng.uniform(0.5, 1.0, size=v6.rates.shape)
    hi = lo * rng.uniform(1.0, 1.5, size=v6.rates.shape)
    inside = lo + (hi - lo) * rng.uniform(size=(300, *lo.shape))
    f = frequencies_batch(v6, rates=np.concatenate([[lo], [hi], inside]))
    c = MinSeparation(sep)
    values = RedesignProblem(v6, V6_BAND, constraints=[c]).parameter_values()
    E = np.zeros((1, 3))
    proven = c.infeasible_within(DesignBox(E, E, f[:1], f[1:2]), values)[0]
    meets = (np.diff(f[2:], axis=1) >= sep).all(axis=1)
    if proven:
        assert not meets.any()
    # on a box that is one design it is that design's check
    one = c.infeasible_within(DesignBox(E, E, f[2:3], f[2:3]), values)[0]
    assert one == (not meets[0])


@pytest.mark.slow
def test_an_impossible_separation_is_proven_without_an_nlp_per_combination(cli):
    """The generator set's 160,000 combinations with --min-separation 8: no combination has
    its modes 8 Hz apart, proven by the box bound of every combination (before it, each
    combination the band let through went to an NLP, one after another: over 10 minutes)."""
    r = cli(
        "optimize", "genset_eight_mounts", "--band", "17.7", "35", "--catalogue",
        "genset_parts", "--objective", "price", "--same", "1_left=2_right", "3_left=4_right",
        "5_left=6_right", "7_left=8_right", "--min-separation", "8", "--max-nodes", "1",
        "--json",
    )  # fmt: skip
    data = json.loads(r.out)
    facts = data["summary"]["extra"]["catalogue"]
    assert r.code == 1 and data["status"] == "infeasible", r.err
    assert facts["certificate"] == "proven" and facts["parts"] is None
    assert facts["enumeration"]["agrees"] and facts["enumeration"]["objective"] is None
    assert facts["enumeration"]["checked"] == 0  # screened out, none through the NLP


@pytest.mark.parametrize("share", [38.0, 42.0])
def test_a_criterion_without_a_box_proof_is_checked_in_numpy_before_any_nlp(
    v6, v6_parts, share, monkeypatch
):
    """Energy shares have no proof over a box: each combination the band lets through was an
    NLP of its own (86-87 here). The numpy check of the one design (what the NLP's answer is
    judged by) comes first now: the same parts and price, 2 NLPs."""
    from mountopt.criteria import MinEnergyShare
    from mountopt.optimize import branch_bound

    def run():
        r = optimize(v6, V6_BAND, variant="price", catalogue=v6_parts,
                     constraints=[MinEnergyShare(share)], raise_on_failure=False)  # fmt: skip
        assert r.success, r.message
        return r.facts.extra["catalogue"]

    checked = run()
    monkeypatch.setattr(branch_bound._Search, "meets_criteria", lambda *_: True)
    by_nlp = run()
    assert checked["parts"] == by_nlp["parts"] and checked["price"] == by_nlp["price"]
    assert checked["certificate"] == by_nlp["certificate"] == "proven"
    assert checked["enumeration"]["agrees"] and by_nlp["enumeration"]["agrees"]
    assert checked["nlp_solves"] <= 3 < 20 < by_nlp["nlp_solves"]


# --- the search ----------------------------------------------------------------------------------
def test_v6_price_fixed_geometry_equals_enumerating_all_20736(v6, v6_parts):
    """The issue's first "What to show": the V-6, 12 parts, fixed geometry, the cheapest parts
    that clear 9-13.5 Hz and carry their loads: the same answer as all 12^4 combinations."""
    r = optimize(v6, V6_BAND, variant="price", catalogue=v6_parts)
    facts = r.facts.extra["catalogue"]
    assert r.success and facts["certificate"] == "proven" and facts["gap"] == 0.0
    assert facts["combinations"] == 12**4 == 20736
    combos, feasible, price = independent_enumeration(v6, v6_parts, V6_BAND, [[0], [1], [2], [3]])
    best = float(price[feasible].min())
    assert r.penalties.objective == pytest.approx(best, rel=1e-12)
    assert facts["price"] == pytest.approx(best, rel=1e-12)
    chosen = tuple(v6_parts.index(r.to_dict()["catalogue"][m]) for m in v6.mount_names)
    assert feasible[combos.tolist().index(list(chosen))]
    # the module's own enumeration (which also checks the winner in full) agrees
    assert facts["enumeration"]["agrees"] and facts["enumeration"]["combinations"] == 20736
    assert facts["nodes"] < 100 and facts["examined"] <= 20736  # small nodes are screened whole
    # the final design is the parts: their rates exactly, their names, checked with eigh
    for m, name in zip(r.final.mounts, (v6_parts.names[i] for i in chosen), strict=True):
        assert m.part == name and m.stiffness == v6_parts.part(name).stiffness
    np.testing.assert_allclose(r.frequencies_hz, mountopt.natural_frequencies(r.final), rtol=1e-10)
    f = r.design.frequencies_hz
    assert not np.any((f > V6_BAND[0]) & (f < V6_BAND[1]))


def test_an_infeasible_catalogue_is_proven_so(v6):
    """Parts all too stiff to clear the band from above or below: no combination, proven."""
    stiff = Catalogue(tuple(Part(f"S{i}", tuple(k * (1.3 + 0.1 * i) for k in v6.rates[0]), price=10.0 + i)
                            for i in range(4)))  # fmt: skip
    r = optimize(v6, V6_BAND, variant="price", catalogue=stiff, raise_on_failure=False)
    facts = r.facts.extra["catalogue"]
    assert not r.success and r.status == "infeasible"
    assert facts["parts"] is None and facts["certificate"] == "proven"
    assert facts["enumeration"]["agrees"] and facts["enumeration"]["objective"] is None
    assert "no combination of the 256 meets every criterion (proven" in r.message


@pytest.mark.slow
def test_genset_pairs_fixed_geometry_proven_and_written(tmp_path, cli):
    """Eight mounts in four left/right pairs, the shipped 20 parts: proven optimal (160,000
    combinations, checked by enumeration here), written with a part key per mount."""
    out = tmp_path / "genset_parts.toml"
    r = cli("optimize", "genset_eight_mounts", "--band", "17.7", "35", "--catalogue",
            "genset_parts", "--same", *PAIRS, "--objective", "price", "--json", "--out", out)  # fmt: skip
    assert r.code == 0, r.err
    d = json.loads(r.out)
    facts = d["summary"]["extra"]["catalogue"]
    assert d["gap"] == 0.0 and facts["certificate"] == "proven"
    assert facts["combinations"] == 20**4 and facts["enumeration"]["agrees"]
    genset = mountopt.load_problem("genset_eight_mounts")
    parts = read_catalogue("genset_parts")
    groups = [[0, 1], [2, 3], [4, 5], [6, 7]]
    _, feasible, price = independent_enumeration(genset, parts, GENSET_BAND, groups)
    assert d["objective"] == pytest.approx(float(price[feasible].min()), rel=1e-12)
    chosen = d["catalogue"]
    for a, b in (p.split("=") for p in PAIRS):
        assert chosen[a] == chosen[b]
    # the written file: the parts' rates and names, and a plain analysis agrees
    written = mountopt.load_problem(out)
    for m in written.mounts:
        assert m.part == chosen[m.name] and m.stiffness == parts.part(m.part).stiffness
    from mountopt.analysis.static import static_deflection

    loads = static_deflection(written).mounts["force_compression_N"].abs()
    for m in written.mounts:
        assert loads[m.name] <= parts.part(m.part).max_load * (1 + 1e-7)
    f = np.asarray(mountopt.natural_frequencies(written))
    assert not np.any((f > GENSET_BAND[0]) & (f < GENSET_BAND[1]))


def test_free_orientation_reports_a_relaxation_gap_and_a_proven_one(v6):
    """With angles continuous the bounds come from NLP relaxations (local solves): the gap is
    said to be theirs, and the proven gap (prices only) is given beside it."""
    parts = synthetic_catalogue(v6, 5, seed=3, rated_deflection_m=(0.003, 0.008))
    r = optimize(v6, V6_BAND, variant="price", catalogue=parts, vary=["orientation"],
                 bounds={"orientation": 10.0}, gap=0.01, raise_on_failure=False)  # fmt: skip
    facts = r.facts.extra["catalogue"]
    assert facts["method"] == "NLP relaxations"
    if facts["parts"] is None:  # (then it says it proved nothing)
        assert facts["certificate"] == "relaxation" and "not a proof" in r.message
        return
    assert r.success and facts["gap"] <= 0.01
    assert facts["proven_gap"] is not None and facts["proven_gap"] >= facts["gap"]
    assert (facts["certificate"] == "proven") == (facts["proven_gap"] <= facts["gap"] + 1e-12)
    assert facts["nlp_solves"] >= facts["nodes"] - facts["examined"]
    # the design is verified: its parts' rates, angles within 10 deg, the band clear
    assert max(abs(r.final.orientations - v6.orientations).ravel()) <= 10.0 + 1e-6
    f = r.design.frequencies_hz
    assert not np.any((f > V6_BAND[0]) & (f < V6_BAND[1]))


def test_size_objective_and_relax_and_round_are_reported(v6, v6_parts):
    """clear-band with a catalogue: the parts nearest the original design (S of the rates'
    normalised changes), proven; relax-and-round's parts and verdict are in the facts."""
    r = optimize(v6, V6_BAND, variant="clear-band", catalogue=v6_parts)
    facts = r.facts.extra["catalogue"]
    assert r.success and facts["certificate"] == "proven" and facts["enumeration"]["agrees"]
    assert r.penalties.objective == pytest.approx(float(r.E @ r.E), rel=1e-12)
    rr = facts["relax_and_round"]
    assert set(rr) >= {"parts", "feasible", "objective", "relaxation"}
    if rr["feasible"]:
        assert rr["objective"] >= facts["objective"] * (1 - 1e-9)


def test_only_the_named_mounts_take_parts(v6, v6_parts):
    """``mounts=``: mounts 1, 3 and 4 choose parts (12^3 combinations), mount 2 keeps its
    rates and has no part; the answer is the cheapest of an independent enumeration."""
    r = optimize(v6, V6_BAND, variant="price", catalogue=v6_parts, mounts=["1", "3", "4"])
    facts = r.facts.extra["catalogue"]
    assert r.success and facts["certificate"] == "proven" and facts["combinations"] == 12**3
    assert set(facts["parts"]) == {"1", "3", "4"}
    combos, feasible, price = independent_enumeration(v6, v6_parts, V6_BAND, [[0], [2], [3]])
    assert r.penalties.objective == pytest.approx(float(price[feasible].min()), rel=1e-12)
    chosen = [v6_parts.index(facts["parts"][m]) for m in ("1", "3", "4")]
    assert feasible[combos.tolist().index(chosen)]
    assert r.final.mounts[1].part is None and r.final.mounts[1].stiffness == v6.mounts[1].stiffness


def test_force_variant_chooses_the_least_force_of_the_parts_that_carry_the_load():
    """``variant="force"`` over 6 parts at mounts 1 and 2 of the V-6 at idle: the relaxations'
    answer (said to be theirs: IPOPT is local) is the least peak RSS mount force over
    600-750 rpm among the 36 combinations whose static loads are within the parts' ratings,
    each combination's force from a plain forced response on a 4001-point grid. (The least
    force of all, parts 1 and 1, overloads part 1 at mount 1: the load check matters.)"""
    from mountopt.analysis import frequency_response
    from mountopt.analysis.static import static_deflection

    idle = mountopt.load_problem("v6_diesel_idle")
    parts = synthetic_catalogue(idle, 6, seed=2, rated_deflection_m=(0.003, 0.008))
    r = optimize(idle, None, variant="force", catalogue=parts, mounts=["1", "2"])
    facts = r.facts.extra["catalogue"]
    assert r.success and facts["combinations"] == 36
    assert facts["certificate"] == "relaxation" and facts["method"] == "NLP relaxations"
    peaks, feasible = {}, {}
    for combo in itertools.product(range(len(parts)), repeat=2):
        mounts = list(idle.mounts)
        for m, i in enumerate(combo):
            mounts[m] = mounts[m].replace(stiffness=parts.parts[i].stiffness)
        system = idle.replace(mounts=tuple(mounts))
        response = frequency_response(system, rpm=(600.0, 750.0), points=4001)
        peaks[combo] = float(np.max(response.rss_mount_force_n))
        loads = static_deflection(system).mounts["force_compression_N"].abs().to_numpy()
        feasible[combo] = all(
            loads[m] <= parts.parts[i].max_load * (1 + 1e-7) for m, i in enumerate(combo)
        )
    best = min((c for c in peaks if feasible[c]), key=peaks.get)
    assert min(peaks, key=peaks.get) != best  # the overloaded combination transmits less
    chosen = tuple(parts.index(r.to_dict()["catalogue"][m]) for m in ("1", "2"))
    assert feasible[chosen]
    # grids of 401 (and its refinements) against 4001 points: about 1e-5 apart here
    assert peaks[chosen] <= peaks[best] * (1 + 1e-4)
    assert r.peak_force_n == pytest.approx(peaks[chosen], rel=1e-4)


# --- the problem -----------------------------------------------------------------------------------
def test_a_catalogue_problem_round_trips_and_a_node_is_data(v6, v6_parts):
    p = RedesignProblem(v6, V6_BAND, variant="price", catalogue=v6_parts, same=["1=2"])
    again = RedesignProblem.from_json(p.to_json())
    assert again.to_dict() == p.to_dict() and again.catalogue == v6_parts
    node = p.replace(allowed_parts=((0, 1), (5,), (2, 3, 4)))
    assert node.structure_key() == p.structure_key()  # one build serves every node
    assert p.vary == ("rates",) and [len(g) for g in p.catalogue_layout.groups] == [2, 1, 1]
    lo, hi = node.lower, node.upper
    E = node.catalogue_layout.changes_of((0, 5, 2))
    assert np.all(lo <= E + 1e-12)
    assert np.all(hi >= E - 1e-12)
    assert [c.name for c in p.criteria] == ["band_clearance", "part_load"]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"variant": "price"}, "the price variant chooses catalogue parts: give catalogue="),
        ({"variant": "clear-band", "same": ["1=2"]}, "same chooses among catalogue parts"),
        (
            {"variant": "price", "objective": "price"},
            "the cheapest catalogue parts are variant='price'",
        ),
        (
            {"catalogue": True, "vary": ["stiffness"]},
            "vary stiffness: with a catalogue the rates are the parts'",
        ),
        ({"catalogue": True, "same": ["1=5"]}, "same '1=5': unknown mount '5'"),
        ({"catalogue": True, "same": ["1=2", "2=3"]}, "mount 2 is in two groups"),
        (
            {"catalogue": True, "link_rates": ["lateral=fore_aft"], "vary": ["rates"]},
            "linked rates",
        ),
        ({"catalogue": True, "fix": ["1.lateral"]}, "mount 1: some of its rates are fixed"),
    ],
)
def test_bad_catalogue_options_are_one_line_errors(v6, v6_parts, kwargs, message):
    kwargs = dict(kwargs)
    if kwargs.pop("catalogue", None):
        kwargs["catalogue"] = v6_parts
    with pytest.raises(DesignError) as info:
        RedesignProblem(v6, V6_BAND, **{"variant": "clear-band", **kwargs})
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_variant_with_a_solve_of_its_own_is_refused_with_a_catalogue(v6, v6_parts):
    """reliability's correction loop and verification are not a node's solve: one line."""
    with pytest.raises(DesignError) as info:
        RedesignProblem(v6, V6_BAND, variant="reliability", catalogue=v6_parts,
                        variant_options={"tolerance": {"stiffness": 0.1}})  # fmt: skip
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("the reliability variant solves in its own way")


def test_the_web_app_offers_no_variant_that_needs_a_catalogue():
    """The page has no catalogue to give: it offers every registered variant but price."""
    from mountopt.app.redesign import variants
    from mountopt.optimize.variants import VARIANTS

    assert "price" in VARIANTS.names() and VARIANTS["price"].requires_catalogue
    assert variants() == tuple(n for n in VARIANTS.names() if n != "price")


def test_a_part_without_a_price_and_other_loss_factors_are_refused(v6):
    unpriced = Catalogue((Part("A", (2e5, 5e4, 5e4), price=3.0), Part("B", (3e5, 6e4, 6e4))))
    with pytest.raises(DesignError, match="part B of catalogue has no price"):
        RedesignProblem(v6, V6_BAND, variant="price", catalogue=unpriced)
    genset = mountopt.load_problem("genset_eight_mounts")
    wet = Catalogue((Part("W", (1e6, 5e5, 5e5), loss_factor=0.3, price=1.0),))
    with pytest.raises(DesignError, match=r"part W has loss factor 0\.3, mount 1_left 0\.12"):
        RedesignProblem(genset, variant="force", catalogue=wet)


def test_a_rounded_design_keeps_its_parts_rates(v6):
    from mountopt.model.design import round_design

    parted = v6.replace(mounts=(v6.mounts[0].replace(stiffness=(223667.4, 44733.6, 44733.2),
                                                     part="X"), *v6.mounts[1:]))  # fmt: skip
    moved = parted.with_design(positions=parted.positions + 1.2345e-4)
    rounded = round_design(moved, v6)
    assert rounded.mounts[0].stiffness == (223667.4, 44733.6, 44733.2)
    assert rounded.mounts[0].part == "X"


# --- the command line ------------------------------------------------------------------------------
def test_cli_catalogue_json_and_errors(cli, tmp_path, v6, v6_parts):
    path = tmp_path / "v6_parts.csv"
    lines = ["part, compression, lateral, fore_aft, price, max_load"]
    lines += [f"{p.name}, {p.stiffness[0]}, {p.stiffness[1]}, {p.stiffness[2]}, {p.price}, "
              f"{p.max_load}" for p in v6_parts.parts]  # fmt: skip
    path.write_text("\n".join(lines) + "\n")
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--catalogue", path,
            "--objective", "price", "--json")  # fmt: skip
    assert r.code == 0, r.err
    d = json.loads(r.out)
    assert set(d["catalogue"]) == {"1", "2", "3", "4"} and d["gap"] == 0.0
    assert d["objective"] == pytest.approx(d["summary"]["extra"]["catalogue"]["price"])
    assert d["problem"]["variant"] == "price"
    bad = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--catalogue", path,
              "--variant", "penalty", "--objective", "price")  # fmt: skip
    assert bad.code == 2 and "--objective price is the price variant" in bad.err
    assert len(bad.err.strip().splitlines()) == 1
    bad = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--same", "1=2")
    assert bad.code == 2 and "--same chooses among catalogue parts: give --catalogue" in bad.err
    path.write_text(path.read_text().replace(f"{v6_parts.parts[3].price}", "cheap"))
    bad = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--catalogue", path)
    assert bad.code == 2
    assert bad.err.strip() == f"mountopt: error: {path}:5: price: expected a number, got 'cheap'"


def test_a_search_stopped_short_reports_the_enumerated_optimum(v6, v6_parts):
    """At its node limit the search has a gap; with every combination enumerated and checked,
    the optimum is known: it is the answer, and the message says how it was found."""
    full = optimize(v6, V6_BAND, variant="price", catalogue=v6_parts)
    short = optimize(v6, V6_BAND, variant="price", catalogue=v6_parts, max_nodes=2)
    facts = short.facts.extra["catalogue"]
    assert facts["node_limit"] and facts["nodes"] <= 3
    assert short.penalties.objective == pytest.approx(full.penalties.objective, rel=1e-12)
    assert facts["enumeration"]["adopted"]  # two nodes do not reach the optimum here
    assert facts["search_objective"] is None or facts["search_objective"] > facts["objective"]
    assert "proven optimal by enumerating all 20,736 combinations" in short.message
    assert facts["gap"] == 0.0 and facts["certificate"] == "proven"


# --- issue 24's tryout: starts, a search stopped short of its gap, --objective, short rows --
def test_a_search_with_several_starts_runs_and_is_reproducible(v6):
    """``starts`` > 1 seeds each node's random starts from the search's seed and the node's
    number (the root relaxation's too): the same seed gives the same search."""
    parts = synthetic_catalogue(v6, 5, seed=3, rated_deflection_m=(0.003, 0.008))
    kw = dict(variant="price", catalogue=parts, vary=["orientation"], gap=0.01,
              bounds={"orientation": 10.0}, raise_on_failure=False, starts=3, seed=4)  # fmt: skip
    a, b = optimize(v6, V6_BAND, **kw), optimize(v6, V6_BAND, **kw)
    fa, fb = a.facts.extra["catalogue"], b.facts.extra["catalogue"]
    one = optimize(v6, V6_BAND, **{**kw, "starts": 1}).facts.extra["catalogue"]
    assert fa["nlp_solves"] > one["nlp_solves"]  # the nodes did solve from 3 starts
    assert (fa["parts"], fa["objective"], fa["nodes"], fa["nlp_solves"]) == (
        fb["parts"], fb["objective"], fb["nodes"], fb["nlp_solves"]
    )  # fmt: skip
    np.testing.assert_array_equal(a.E, b.E)
    if a.success:  # the answer is a design of the parts, the band clear
        f = a.design.frequencies_hz
        assert not np.any((f > V6_BAND[0]) & (f < V6_BAND[1]))


def test_cli_catalogue_search_with_starts(cli):
    r = cli("optimize", "v6_diesel", "--band", "9", "13.5", "--catalogue", "genset_parts",
            "--starts", "3", "--json")  # fmt: skip
    assert r.code == 0, r.err
    assert json.loads(r.out)["summary"]["extra"]["catalogue"]["certificate"] == "proven"


def test_a_search_stopped_short_of_its_gap_is_not_a_success(cli, tmp_path):
    """The genset without pairs (20^8 combinations, too many to enumerate) stopped at 200
    nodes: its best set is feasible and checked, but not proven within the gap asked (0 %):
    ``gap_not_reached``, exit 1, not written, as an iteration limit; with a gap it did
    reach, the same search is a success."""
    out = tmp_path / "short.toml"
    base = ["optimize", "genset_eight_mounts", "--band", "17.7", "35", "--catalogue",
            "genset_parts", "--objective", "price", "--max-nodes", "200"]  # fmt: skip
    r = cli(*base, "--out", out, "--json")
    assert r.code == 1, r.err
    d = json.loads(r.out)
    facts = d["summary"]["extra"]["catalogue"]
    assert d["status"] == "gap_not_reached" and not d["success"]
    assert facts["node_limit"] and facts["gap"] > 0.01 and facts["gap_asked"] == 0.0
    assert "NOT proven optimal as asked (a larger --max-nodes or a looser --gap)" in d["message"]
    assert f"within {100 * facts['gap']:.2g} %" in d["message"]  # the gap it reached
    assert not out.exists() and "not a success (gap_not_reached)" in r.err
    f = np.array(d["frequencies_hz"])  # the best set found is a checked design all the same
    assert not np.any((f > GENSET_BAND[0]) & (f < GENSET_BAND[1]))
    reached = cli(*base, "--gap", "50", "--json")  # (it stops sooner: another set)
    assert reached.code == 0, reached.err
    d = json.loads(reached.out)
    assert d["status"] == "optimal" and d["summary"]["extra"]["catalogue"]["gap"] <= 0.5


def test_free_angles_stopped_short_of_the_gap_asked_is_not_a_success(cli):
    """The README's free-angle command at 20 nodes: within 26 %, not the 1 % asked."""
    r = cli("optimize", "genset_eight_mounts", "--band", "17.7", "35", "--catalogue",
            "genset_parts", "--objective", "price", "--same", *PAIRS, "--vary", "orientation",
            "--bound", "orientation=15", "--gap", "1", "--max-nodes", "20")  # fmt: skip
    assert r.code == 1, r.err
    status = next(line for line in r.out.splitlines() if line.startswith("status:"))
    assert status.startswith("status: gap_not_reached (NOT a success)")
    assert "stopped at the node limit (20)" in status and "NOT proven within 1 % as asked" in status


def test_an_enumeration_closes_a_search_stopped_short_at_the_same_answer(v6, v6_parts):
    """At 10 nodes the V-6's search has found the optimum without proving it; the enumeration
    of all 20,736 combinations proves it: a success, gap 0, and said how."""
    r = optimize(v6, V6_BAND, variant="price", catalogue=v6_parts, max_nodes=10)
    facts = r.facts.extra["catalogue"]
    assert facts["node_limit"] and not facts["enumeration"]["adopted"]
    assert facts["enumeration"]["closes"] and facts["search_objective"] == facts["objective"]
    assert r.success and facts["gap"] == 0.0 and facts["certificate"] == "proven"
    assert "proven optimal by enumerating all 20,736 combinations" in r.message
    assert "had found the same" in r.message


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--objective", "cost"],
         "unknown --objective 'cost'; valid choices: 'price', 'size', 'size_penalty', "
         "'sum_squares'"),
        (["--objective", "prize"], "unknown --objective 'prize'; did you mean 'price'?"),
        (["--variant", "force", "--objective", "price"],
         "--objective price is the price variant (the cheapest parts, a band cleared if given; "
         "--variant clear-band or price with it mean the same); --variant force minimises its "
         "own objective: choose one"),
    ],
)  # fmt: skip
def test_objective_errors_name_the_command_line_s_choices(cli, args, message):
    r = cli("optimize", "genset_eight_mounts", "--band", "17.7", "35", "--catalogue",
            "genset_parts", *args)  # fmt: skip
    assert r.code == 2 and r.err.strip() == f"mountopt: error: {message}"


def test_clear_band_with_price_is_the_price_objective_under_the_band(cli):
    """``--variant clear-band --objective price`` is the price variant (the help says so),
    with clear-band's band required; ``sweep`` has no catalogue: its choices are its own."""
    args = ["optimize", "v6_diesel", "--catalogue", "genset_parts", "--objective", "price"]
    r = cli(*args, "--band", "9", "13.5", "--variant", "clear-band", "--json")
    assert r.code == 0, r.err
    assert json.loads(r.out)["problem"]["variant"] == "price"
    r = cli(*args, "--variant", "clear-band")
    assert r.code == 2 and "--variant clear-band --objective price clears a band" in r.err
    help_text = " ".join(cli("optimize", "--help").out.split())
    assert "with --variant clear-band or price the same" in help_text
    r = cli("sweep", "v6_diesel", "--band", "9", "13.5", "--objective", "cost", "--out", "x.csv")
    assert r.code == 2
    assert r.err.strip().endswith("unknown --objective 'cost'; valid choices: 'size_penalty', "
                                  "'sum_squares'")  # fmt: skip


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("B-7, 150, 150, 40, 0.12, 15.5,", "B-7, 150, 150, 40, 0.12, 15.5"),
         "parts.csv:5: 6 cells, the header has 7"),
        (("A-1, 220, 60, 60, 0.1, 18.40, 0.9", "A-1, 220, 60, 60, 0.1, 18.40, 0.9, 7"),
         "parts.csv:3: 8 cells, the header has 7"),
        (("A-2, 300, 80, 75, , 21.00, 1.2", "A-2, 300, 80, 75, 21.00, 1.2"),
         "parts.csv:4: 6 cells, the header has 7"),
    ],
)  # fmt: skip
def test_a_row_with_fewer_or_more_cells_than_the_header_is_refused(tmp_path, change, message):
    """A dropped cell would shift or lose a part's values (its rated load, and with it the
    load check); an extra one is pandas' "Error tokenizing data": one line each."""
    path = tmp_path / "parts.csv"
    assert change[0] in CSV
    path.write_text(CSV.replace(*change))
    with pytest.raises(ProblemFileError) as info:
        read_catalogue(path)
    assert str(info.value).startswith(str(tmp_path / message))
    assert "\n" not in str(info.value)


def test_cell_counts_skip_comments_and_keep_quoted_cells(tmp_path):
    """A comment is not a row, nor its text cells; a quoted cell may hold commas and a line
    break: the line named is the file's."""
    path = tmp_path / "parts.csv"
    path.write_text('# parts\npart, compression, lateral, fore_aft, max_load\n'
                    '"A-1, soft", 1e5, 5e4, 5e4, 900  # rated, 1 %\n"B\n2", 2e5, 1e5, 1e5, 1800\n'
                    'C, 3e5, 1e5, 1e5\n')  # fmt: skip
    with pytest.raises(ProblemFileError) as info:
        read_catalogue(path)
    assert str(info.value).startswith(f"{path}:6: 4 cells, the header has 5")
    path.write_text(path.read_text().replace("C, 3e5, 1e5, 1e5", "C, 3e5, 1e5, 1e5, 2700"))
    c = read_catalogue(path)
    assert [p.name for p in c.parts] == ["A-1, soft", "B\n2", "C"]
    assert [p.max_load for p in c.parts] == [900.0, 1800.0, 2700.0]
