"""`basis = "ritz"` parameter files and `brakegen modes` / `brakegen stability` on them.

References: the onsets of an independent call of ``ritz_quadrature.assemble`` (the quadrature
reference; the commands assemble with the generated block kernels, ``ritz_assembly``) +
``stability.flutter_onsets`` in the test (compared by :func:`assert_same_onsets`); the FE reference values of the reference brake (free
shoes, surface friction; bench/ritz_vs_fe.py, the FE of tests/test_ritz_vs_fe.py) within 2 %;
``scipy.linalg.eigh(K0, M)`` for the μ = 0 frequencies; the paper output before the change (a
file without ``basis``) for byte-identity.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg as sl

from conftest import assert_usage_error

#: FE reference onsets μ_c of the reference brake, free shoes, friction at the contact surface
#: (bench/ritz_vs_fe.py "reference, free, surface"; FE converged to < 0.1 %).
FE_ONSETS = (0.0757, 0.4814, 0.6476, 1.4217)
# A small basis (n = 41) that already has the first four onsets within 0.2 % of the FE values.
ORDERS = list(range(8))
MODES = {"symmetric": 2, "antisymmetric": 2, "rigid": True}
PIN = {"start": {"radial": 1e9, "tangential": 1e9}, "end": {"tangential": 1e8}}
RITZ = ('\n[model.ritz]\ndrum_orders = [0, 1, 2, 3, 4, 5, 6, 7]\n'
        'shoe_modes = { symmetric = 2, antisymmetric = 2, rigid = true }\n')
SUPPORTS = ('\n[leading.supports]\nstart = { radial = 1e9, tangential = 1e9 }\nend = { tangential = 1e8 }\n'
            '\n[trailing.supports]\nstart = { radial = 1e9, tangential = 1e9 }\nend = { tangential = 1e8 }\n')


def ritz_text(extra: str = RITZ, model_lines: str = 'basis = "ritz"', damping: str | None = None) -> str:
    from brakegen import params

    text = params.reference_text("paper")
    if damping is not None:
        old = "damping  = { drum = 0.0, leading = 0.0, trailing = 0.0 }"
        assert text.count(old) == 1
        text = text.replace(old, damping)
    assert text.count("\n[model]\n") == 1
    return text.replace("\n[model]\n", f"\n[model]\n{model_lines}\n", 1) + extra


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("ritz")
    (d / "free.toml").write_text(ritz_text(), encoding="utf-8")
    (d / "pinned.toml").write_text(ritz_text(RITZ + SUPPORTS), encoding="utf-8")
    return d


def direct(supports=None, orders=ORDERS, modes=MODES):
    """The same brake assembled and solved here, not through params/commands."""
    from brakegen import params
    from brakegen.layout import DofLayout
    from brakegen.ritz_quadrature import assemble

    layout = DofLayout.ritz(drum_orders=orders, drum="extensible", shoe_modes=modes)
    return assemble(params.reference("paper"), layout, friction_at="surface", supports=supports)


@pytest.fixture(scope="module")
def free_system():
    return direct()


def expected_onsets(system, mu_max):
    from brakegen.stability import flutter_onsets

    # the reference brake turns forward with friction 0.4 > 0: onsets are searched at μ > 0
    return [(o.p, o.frequency_hz) for o in flutter_onsets(system.M, system.K0, system.K1, p_max=mu_max)
            if o.frequency_hz < 10_000.0]


def assert_same_onsets(got, want):
    """Onsets (μ_c, f) of the command against the test's own: the two systems agree to ~1e-14
    of each matrix's largest entry (tests/test_ritz_assembly.py), and at an onset — a branch
    point of two eigenvalues — the frequency moves as the square root of such a difference
    (√1e-14 ≈ 1e-7), μ_c (a root of the growth rate) linearly."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    np.testing.assert_allclose(got[:, 0], want[:, 0], rtol=1e-11)
    np.testing.assert_allclose(got[:, 1], want[:, 1], rtol=1e-6)


def test_stability_onsets_equal_flutter_onsets_and_the_fe_reference(cli, files, free_system):
    out = cli("stability", "--params", files / "free.toml", "--json", "--mu-max", "1.5")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    got = [(o["mu_c"], o["frequency_hz"]) for o in data["onsets"]]
    want = sorted(expected_onsets(free_system, 1.5))
    assert len(got) == len(want) >= 4
    assert_same_onsets(got, want)
    # the physics: the first four onsets against the independent FE model, within 2 %
    np.testing.assert_allclose([g[0] for g in got[:4]], FE_ONSETS, rtol=0.02)
    for o in data["onsets"]:
        assert o["mechanism"] == "flutter"
        c = o["content"]
        assert math.isclose(c["drum"] + c["leading"] + c["trailing"], 1.0, rel_tol=1e-12)
        assert math.isclose(sum(c["drum_orders"].values()), c["drum"], rel_tol=1e-9, abs_tol=1e-12)
    # operating point: the complex modes at μ = 0.4 below f_max, against eig of M⁻¹K(μ) here
    op = data["operating_point"]
    assert op["mu"] == 0.4
    lam = np.linalg.eigvals(np.linalg.solve(free_system.M, free_system.K0 + 0.4 * free_system.K1))
    s = 1j * np.sqrt(lam.astype(complex))
    f = np.sort(s.imag / (2 * math.pi))
    f = f[f < 10_000.0]
    np.testing.assert_allclose([m["frequency_hz"] for m in op["modes"]], f, rtol=1e-9, atol=1e-6)
    sigma = max(m["growth_rate"] for m in op["modes"])
    assert math.isclose(sigma, np.max(np.abs(s.real)[s.imag / (2 * math.pi) < 10_000.0]), rel_tol=1e-8)
    assert sigma > 0  # μ = 0.4 is past the S = 5 onset at 0.0757


def test_modes_frequencies_equal_eigh(cli, files, free_system):
    out = cli("modes", "--params", files / "free.toml", "--json")
    assert out.status == 0, out.stderr
    modes = json.loads(out.stdout)["modes"]
    w2 = sl.eigh(free_system.K0, free_system.M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    f = f[f < 10_000.0]
    # atol: the free shoes' rigid rotations are zero up to round-off (~1e-3 Hz)
    np.testing.assert_allclose([m["frequency_hz"] for m in modes], f, rtol=1e-10, atol=1e-2)
    for m in modes:
        c = m["content"]
        assert math.isclose(c["leading_rigid"] + c["leading_flexural"], c["leading"], abs_tol=1e-12)
        assert math.isclose(c["drum"] + c["leading"] + c["trailing"], 1.0, rel_tol=1e-12)
    # the free shoes' two rigid rotations are zero-frequency modes that live in one shoe each
    assert [round(m["content"]["leading_rigid"] + m["content"]["trailing_rigid"], 6) for m in modes[:2]] == [1, 1]
    text = cli("modes", "--params", files / "free.toml")
    assert text.status == 0 and f"{f[2]:10.2f}" in text.stdout


def test_modes_content_is_each_groups_kinetic_energy(cli, files, free_system):
    """``brakegen modes --json`` (Ritz): every mode's content against the definition computed here
    on the quadrature system's own eigh(K0, M) shapes — group g's x_gᵀ M_gg x_g over the sum of
    the groups', the groups read off the layout's Dof records (a drum order's flexural and
    extensional coordinates together; each shoe's rigid and its flexural coordinates); the
    components' shares are sums of their groups'. The two zero-frequency rigid rotations are
    degenerate, so only their summed content is compared. Fails with the cross terms between
    groups included, a shoe's rigid/flexural split swapped, or drum orders merged."""
    out = cli("modes", "--params", files / "free.toml", "--json")
    assert out.status == 0, out.stderr
    modes = json.loads(out.stdout)["modes"]
    system = free_system
    w2, X = sl.eigh(system.K0, system.M)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    keep = f < 10_000.0
    f, X = f[keep], X[:, keep]
    groups = {}
    for i, dof in enumerate(system.layout):
        key = ("drum", str(dof.order)) if dof.component == "drum" else (dof.component, dof.kind)
        groups.setdefault(key, []).append(i)
    assert {k for k in groups if k[0] != "drum"} == {(s, p) for s in ("leading", "trailing") for p in ("rigid", "flexural")}

    def content(x):
        e = {k: float(x[idx] @ system.M[np.ix_(idx, idx)] @ x[idx]) for k, idx in groups.items()}
        total = sum(e.values())
        c = {f"{s}_{p}": e[(s, p)] / total for s in ("leading", "trailing") for p in ("rigid", "flexural")}
        c.update(leading=c["leading_rigid"] + c["leading_flexural"], trailing=c["trailing_rigid"] + c["trailing_flexural"])
        orders = {k[1]: v / total for k, v in e.items() if k[0] == "drum"}
        c.update(drum=sum(orders.values()), **{f"S{S}": v for S, v in orders.items()})
        return c

    def flat(m):
        c = dict(m["content"])
        c.update({f"S{S}": v for S, v in c.pop("drum_orders").items()})
        return c

    assert len(modes) == len(f) and np.all(f[2:] > 100.0) and np.all(f[:2] < 1.0)
    want = [content(x) for x in X.T]
    got = [flat(m) for m in modes]
    rigid_got = {k: got[0][k] + got[1][k] for k in want[0]}
    rigid_want = {k: want[0][k] + want[1][k] for k in want[0]}
    pairs = [(rigid_got, rigid_want)] + list(zip(got[2:], want[2:]))
    assert np.min(np.diff(f[2:]) / f[3:]) > 1e-3  # the rest are well separated: shapes unique
    for g, w in pairs:
        assert set(g) == set(w)
        for k in w:
            assert g[k] == pytest.approx(w[k], abs=1e-8), k
    # the content says something: a drum mode of mixed orders and a shoe's flexural mode
    assert max(sum(v > 0.01 for k, v in w.items() if k.startswith("S")) for w in want[2:]) >= 2
    assert max(w["leading_flexural"] for w in want) > 0.3
    assert max(min(w["trailing_rigid"], w["trailing_flexural"]) for w in want[2:]) > 0.01


def test_supports_change_the_onsets(cli, files, free_system):
    # |mu| <= 0.1 (the pinned S = 5 onset is at 0.051): the stiff pins make the scan slow
    out = cli("stability", "--params", files / "pinned.toml", "--json", "--mu-max", "0.1")
    assert out.status == 0, out.stderr
    got = [(o["mu_c"], o["frequency_hz"]) for o in json.loads(out.stdout)["onsets"]]
    want = sorted(expected_onsets(direct({"leading": PIN, "trailing": PIN}), 0.1))
    assert len(got) == len(want) >= 1
    assert_same_onsets(got, want)
    free = sorted(expected_onsets(free_system, 0.1))
    assert len(got) != len(free) or not np.allclose(got, free, rtol=1e-3)


def test_text_stability_lists_onsets(cli, files, free_system):
    """The text tables state the test's own onsets (quadrature assembly + flutter_onsets) and the
    complex modes at μ = 0.4 (eig of M⁻¹K(μ) here) to their printed digits: μ_c to 4 decimals,
    onset Hz to 1, mode Hz to 2, σ to 1 (undamped modes that do not grow print 0)."""
    out = cli("stability", "--params", files / "free.toml", "--mu-max", "0.1")
    assert out.status == 0, out.stderr
    lines = out.stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.split()[:2] == ["mu_c", "onset"]) + 1
    rows = [line.split() for line in lines[start:start + 20] if line.strip()]
    rows = rows[:next(i for i, r in enumerate(rows) if r[0] == "Complex")]
    want = sorted(expected_onsets(free_system, 0.1))
    assert len(rows) == len(want) >= 1
    for row, (mu, f) in zip(rows, want):
        assert abs(float(row[0]) - mu) <= 0.5e-4 + 1e-12 and abs(float(row[1]) - f) <= 0.05 + 1e-9, (row, mu, f)
    assert "Complex modes at mu = 0.4" in out.stdout
    head = next(i for i, line in enumerate(lines) if line.startswith("mode ") and "f [Hz]" in line)
    modes = [line.split() for line in lines[head + 1:] if line.strip() and line.split()[0].isdigit()]
    lam = np.linalg.eigvals(np.linalg.solve(free_system.M, free_system.K0 + 0.4 * free_system.K1))
    s = 1j * np.sqrt(lam.astype(complex))  # principal root: ω ≥ 0; a flutter pair gives ±σ
    s = s[s.imag / (2 * math.pi) < 10_000.0]
    assert len(modes) == len(s)
    got = sorted((float(r[1]), float(r[2])) for r in modes)
    for (f, sigma), ref in zip(got, sorted(zip(s.imag / (2 * math.pi), s.real))):
        assert abs(f - ref[0]) <= 0.005 + 1e-9, (f, ref)
        assert abs(sigma - ref[1]) <= 0.05 + 5e-4 * abs(ref[1]), (sigma, ref)  # 4 significant digits
    assert max(r[1] for r in got) > 100  # the S = 5 flutter pair grows at μ = 0.4


BAD = [
    ('basis = "ritzz"', RITZ, "model.basis"),
    ('basis = 1', RITZ, "model.basis"),
    ('basis = "ritz"', "", "[model.ritz]"),
    ('', RITZ, "[model.ritz]"),
    # the Ritz settings of a paper-basis file are validated (then unused)
    ('basis = "paper"', "\n[model.ritz]\ndrum_order = [0, 1]\n", "model.ritz.drum_order"),
    ('basis = "paper"', RITZ + "\n[trailing.supports]\nstart = { radial = -1.0 }\n", "trailing.supports.start.radial"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_order = [0, 1]\n", "model.ritz.drum_order"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_orders = [0, 1]\ndrum_max_order = 3\n", "drum_max_order"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_orders = [0, 1.5]\n", "model.ritz.drum_orders"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_orders = [2, 2]\n", "model.ritz.drum_orders"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_orders = [-1]\n", "model.ritz.drum_orders"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_orders = 3\n", "model.ritz.drum_orders"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = -1\n", "model.ritz.drum_max_order"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\ndrum = \"stiff\"\n", "model.ritz.drum"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\nfriction_at = \"surfce\"\n", "model.ritz.friction_at"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\nf_max = 0\n", "model.ritz.f_max"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\nf_max = \"1e4\"\n", "model.ritz.f_max"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\nshoe_modes = { symetric = 2 }\n",
     "model.ritz.shoe_modes.symetric"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\nshoe_modes = { symmetric = 2.0 }\n",
     "model.ritz.shoe_modes.symmetric"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\nshoe_modes = { rigid = 1 }\n",
     "model.ritz.shoe_modes.rigid"),
    ('basis = "ritz"', "\n[model.ritz]\ndrum_max_order = 4\nshoe_modes = 3\n", "model.ritz.shoe_modes"),
    ('basis = "ritz"', RITZ + "\n[leading.supports]\nmiddle = { radial = 1.0 }\n", "leading.supports.middle"),
    ('basis = "ritz"', RITZ + "\n[trailing.supports]\nstart = { radial = -1.0 }\n", "trailing.supports.start.radial"),
    ('basis = "ritz"', RITZ + "\n[trailing.supports]\nstart = { axial = 1.0 }\n", "trailing.supports.start.axial"),
    ('basis = "ritz"', RITZ + "\n[trailing.supports]\nend = { radial = true }\n", "trailing.supports.end.radial"),
    ('basis = "ritz"', RITZ + "\n[trailing.supports]\nend = 5\n", "trailing.supports.end"),
]


@pytest.mark.parametrize("model_lines, extra, key", BAD, ids=[b[2] + str(i) for i, b in enumerate(BAD)])
def test_bad_ritz_keys_are_one_line_errors(cli, tmp_path, model_lines, extra, key):
    path = tmp_path / "bad.toml"
    path.write_text(ritz_text(extra, model_lines), encoding="utf-8")
    assert_usage_error(cli("stability", "--params", path), key)


def test_unknown_ritz_key_suggests_the_nearest(cli, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(ritz_text("\n[model.ritz]\ndrum_max_order = 4\nfriction_ta = \"surface\"\n"), encoding="utf-8")
    assert_usage_error(cli("modes", "--params", path), "model.ritz.friction_ta", "did you mean friction_at")


DAMPING = {"drum": 0.02, "leading": 0.05, "trailing": 0.01}
DAMPING_LINE = "damping = { drum = 0.02, leading = 0.05, trailing = 0.01 }"


def test_component_damping_gives_each_uncoupled_mode_its_ratio(tmp_path):
    """Lining off (L = 0): the components are uncoupled, and the classical result for damping
    proportional in each component's modes is s = −ζω ± iω√(1 − ζ²), i.e. −σ/|s| = ζ of the
    component exactly, |s| = its undamped ω (eigh of the component alone)."""
    import dataclasses

    import scipy.linalg as sl

    from brakegen import params, ritz_analysis
    from brakegen.stability import complex_modes

    path = tmp_path / "damped.toml"
    path.write_text(ritz_text(RITZ + SUPPORTS, damping=DAMPING_LINE), encoding="utf-8")
    brake = params.load(path)
    sys = dataclasses.replace(ritz_analysis.system(brake), L=0.0)
    assert sys.C is not None and np.allclose(sys.C, sys.C.T, rtol=0, atol=1e-12 * np.abs(sys.C).max())
    cm = complex_modes(sys.M, sys.K0, sys.C)
    groups = {c: np.array([i for i, d in enumerate(sys.layout) if d.component == c]) for c in DAMPING}
    omegas = {}
    for comp, idx in groups.items():
        Kc = (sys.K + sys.K_sup)[np.ix_(idx, idx)]
        omegas[comp] = np.sqrt(np.clip(sl.eigh(Kc, sys.M[np.ix_(idx, idx)], eigvals_only=True), 0, None))
    checked = 0
    for k in np.flatnonzero(np.abs(cm.s) > 1.0):
        x = cm.shapes[:, k]
        share = {c: np.linalg.norm(x[idx]) for c, idx in groups.items()}
        comp = max(share, key=share.get)
        assert share[comp] > (1 - 1e-9) * np.linalg.norm(x)  # uncoupled: one component per mode
        wk = abs(cm.s[k])
        assert np.min(np.abs(omegas[comp] - wk)) <= 1e-9 * wk
        assert math.isclose(-cm.s[k].real / wk, DAMPING[comp], rel_tol=1e-7)
        checked += 1
    assert checked >= 20


def test_damped_ritz_onsets_equal_the_dense_scan(cli, tmp_path):
    """Damping reaches the onsets: `brakegen stability` on a damped Ritz brake against the
    brute-force state-space scan (stability.dense) of the same M, C, K0, K1; damping raises the
    first onset above the undamped one."""
    from brakegen import params, ritz_analysis
    from brakegen.stability.dense import dense_onsets

    ritz = RITZ.replace("[0, 1, 2, 3, 4, 5, 6, 7]", "[0, 1, 2, 3, 4, 5, 6]")  # n = 39, for the scan
    damped, undamped = tmp_path / "damped.toml", tmp_path / "undamped.toml"
    damped.write_text(ritz_text(ritz, damping=DAMPING_LINE), encoding="utf-8")
    undamped.write_text(ritz_text(ritz), encoding="utf-8")

    def cli_onsets(path):
        out = cli("stability", "--params", path, "--json", "--mu-max", "0.8")
        assert out.status == 0, out.stderr
        return [(o["mu_c"], o["frequency_hz"]) for o in json.loads(out.stdout)["onsets"]]

    got = cli_onsets(damped)
    sys = ritz_analysis.system(params.load(damped))
    want = [(o.p, o.frequency_hz) for o in dense_onsets(sys.M, sys.K0, sys.K1, sys.C, p_max=0.8, n_grid=801)
            if o.frequency_hz < 10_000.0]
    assert len(got) == len(want) >= 1
    np.testing.assert_allclose(got, want, rtol=1e-5)
    # 1–5 % damping suppresses the weak S = 5 flutter at μ ≈ 0.076 (its growth is tiny)
    assert got[0][0] > 5 * cli_onsets(undamped)[0][0]


def test_max_evals_bounds_a_flickering_count(tmp_path, monkeypatch):
    """A free shoe rotation that damping couples at round-off (C's rows for it 1e-16 of C, not
    exactly 0, as block_damping once left them) is not condensed out; its drifting s ≈ 0 pair
    (a Jordan block: ±√δ for a δ perturbation) makes the count of growing modes flicker. The
    scan must stop bisecting at max_evals — it once ran 48 000 eigen-solves (minutes) on this
    29-DOF brake — and flag what it could not resolve; with C as with_damping builds it (the
    rotations' rows exactly 0) nothing is unresolved and the scan is short."""
    from brakegen import params, ritz_analysis
    from brakegen.stability import flutter_onsets
    from brakegen.stability import onset as on

    path = tmp_path / "damped.toml"
    path.write_text(ritz_text(RITZ.replace("[0, 1, 2, 3, 4, 5, 6, 7]", "[0, 1, 2, 3, 4]"),
                              damping=DAMPING_LINE), encoding="utf-8")
    sys = ritz_analysis.system(params.load(path))
    null = np.flatnonzero(~np.any(sys.C != 0, axis=0))
    assert null.size == 6  # free shoes: C holds no rigid motion
    null = [i for i in null if sys.layout[i].motion == "rotation"]
    assert len(null) == 2  # the two rotations: held by nothing at all
    calls = {"n": 0}
    node = on._Problem.node

    def counted(self, p):
        calls["n"] += 1
        return node(self, p)

    monkeypatch.setattr(on._Problem, "node", counted)
    exact = flutter_onsets(sys.M, sys.K0, sys.K1, sys.C, p_max=0.8, f_max_hz=1e4, max_evals=400)
    assert exact and all(o.unresolved == 0 for o in exact) and calls["n"] < 400
    C = sys.C.copy()
    rng = np.random.default_rng(3)
    noise = 1e-16 * np.abs(C).max() * rng.standard_normal((C.shape[0], len(null)))
    C[:, null] += noise
    C[null, :] += noise.T
    calls["n"] = 0
    got = flutter_onsets(sys.M, sys.K0, sys.K1, C, p_max=0.8, f_max_hz=1e4, max_evals=400)
    assert calls["n"] <= 2 * 400  # bounded by max_evals (the grid and the reports add a few)
    assert any(o.start == "interior" for o in got)
    assert all(o.unresolved > 0 for o in got if o.start == "interior")


def test_paper_basis_is_byte_identical(cli, tmp_path, monkeypatch):
    from brakegen import params

    plain, explicit, switched = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for d in (plain, explicit, switched):
        d.mkdir()
    (plain / "brake.toml").write_text(params.reference_text("paper"), encoding="utf-8")
    (explicit / "brake.toml").write_text(ritz_text("", 'basis = "paper"'), encoding="utf-8")
    # a Ritz file switched to the paper basis: its Ritz settings are unused
    (switched / "brake.toml").write_text(ritz_text(RITZ + SUPPORTS, 'basis = "paper"'), encoding="utf-8")
    outs = []
    for d in (plain, explicit, switched):
        monkeypatch.chdir(d)
        outs.append([cli(c, "--params", "brake.toml", "--json") for c in ("stability", "modes")]
                    + [cli("params", "--check", "brake.toml", "--json")])
    for a, b, c in zip(*outs):
        assert a.status == b.status == c.status == 0, (a.stderr, b.stderr, c.stderr)
        assert a.stdout == b.stdout
        if '"ritz"' not in c.stdout:  # params --check --json shows the file's own tables
            assert a.stdout == c.stdout


def test_drum_max_order_is_orders_zero_to_n():
    from brakegen import params

    a = params.loads(ritz_text("\n[model.ritz]\ndrum_max_order = 8\n"))
    assert a.model.ritz.drum_orders == tuple(range(9))
    assert a.model.ritz.shoe_modes == {"symmetric": 1, "antisymmetric": 1, "rigid": True}
    b = params.loads(ritz_text(RITZ + SUPPORTS))
    assert b.model.ritz.supports_dict == {"leading": PIN | {"end": {"radial": 0.0, "tangential": 1e8}},
                                          "trailing": PIN | {"end": {"radial": 0.0, "tangential": 1e8}}}
    # a round trip through to_toml keeps the Ritz tables
    assert params.loads(b.to_toml()) == b


def test_reverse_rotation_searches_negative_mu(cli, tmp_path, free_system):
    from brakegen.stability import flutter_onsets

    path = tmp_path / "reverse.toml"
    text = ritz_text()
    old = 'rotation = "forward"    #'
    assert text.count(old) == 1
    path.write_text(text.replace(old, 'rotation = "reverse"    #'), encoding="utf-8")
    out = cli("stability", "--params", path, "--json", "--mu-max", "0.5")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    got = [(o["mu_c"], o["frequency_hz"]) for o in data["onsets"]]
    # reverse rotation is μ → −μ (SPEC §1): the onsets of K0 − p·K1
    want = sorted((o.p, o.frequency_hz) for o in flutter_onsets(free_system.M, free_system.K0, -free_system.K1,
                                                                p_max=0.5) if o.frequency_hz < 10_000.0)
    assert len(got) == len(want) >= 1
    assert_same_onsets(got, want)
    assert data["operating_point"]["mu"] == -0.4


def test_operating_modes_say_which_grow_by_the_onset_scans_band(cli, tmp_path):
    """`stability` marks a mode "unstable" exactly as the onset scan judges it: the weakly held
    brake's 19 Hz shoe mode has σ > 0 below its onset (the dense scan's) but is not growing
    there, and is just past it; the stated floor is NEUTRAL·FLOOR·|s|max with |s|max from
    scipy's eigenvalues of the state-space matrix, computed here."""
    from brakegen import ritz_analysis
    from brakegen.stability import solvers
    from brakegen.stability.band import FLOOR, NEUTRAL
    from conftest import weakly_held_brake

    b = weakly_held_brake()
    sys_ = ritz_analysis.system(b)
    (dense,) = [o for o in solvers.get("dense").onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=0.3,
                                                       f_max_hz=b.model.ritz.f_max) if o.frequency_hz < 30.0]
    n = sys_.n
    S = np.block([[np.zeros((n, n)), np.eye(n)], [-sl.solve(sys_.M, sys_.K0), -sl.solve(sys_.M, sys_.C)]])
    top = float(np.max(np.abs(sl.eigvals(S))))
    for factor, grows in ((0.5, False), (1 + 1e-5, True)):
        path = tmp_path / f"held{factor}.toml"
        path.write_text(b.with_value("model.friction", factor * dense.p).to_toml())
        r = cli("stability", "--params", path, "--mu-max", "0.3", "--json")
        assert r.status == 0, r.stderr
        low = [m for m in json.loads(r.stdout)["operating_point"]["modes"] if m["frequency_hz"] < 30.0]
        assert len(low) == 1 and low[0]["growth_rate"] > 0 and low[0]["unstable"] is grows
        assert abs(low[0]["frequency_hz"] - dense.frequency_hz) < (0.05 if grows else 5.0)
        text = cli("stability", "--params", path, "--mu-max", "0.3").stdout
        line = next(x for x in text.splitlines() if "grows only with sigma >" in x)
        assert line.split("sigma >")[1].split()[0] == f"{NEUTRAL * FLOOR * top:.3g}"  # (printed to 3 digits)
        row = next(x for x in text.splitlines() if x.split()[:1] == ["1"] and float(x.split()[1]) < 30.0)
        assert row.split()[5] == ("yes" if grows else "—")


def test_an_onset_on_the_bands_edge_is_marked(cli, tmp_path):
    """The weakly held brake's 20 Hz onset is the band's edge: σ of its branch is positive well
    below it (complex_modes at 0.5·μ_c, computed here); its 4.7 kHz damped crossing is not —
    σ of that branch changes sign at μ_c. JSON says which ("growth_law"), the text marks "*"."""
    from brakegen import ritz_analysis
    from brakegen.stability import complex_modes
    from conftest import weakly_held_brake

    b = weakly_held_brake()
    path = tmp_path / "held.toml"
    path.write_text(b.to_toml())
    r = cli("stability", "--params", path, "--mu-max", "0.6", "--json")
    assert r.status == 0, r.stderr
    ons = json.loads(r.stdout)["onsets"]
    sys_ = ritz_analysis.system(b)

    def sigma(mu, hz):
        cm = complex_modes(sys_.M, sys_.K0 + mu * sys_.K1, sys_.C)
        return float(cm.sigma[np.argmin(np.abs(cm.frequency_hz - hz))])

    laws = {}
    for o in ons:
        below = sigma(o["mu_c"] * (0.5 if o["frequency_hz"] < 30 else 1 - 1e-4), o["frequency_hz"])
        laws[o["frequency_hz"] < 30] = o["growth_law"]
        assert (below > 0) == (o["growth_law"] == "edge")
    assert laws == {True: "edge", False: "linear"}
    text = cli("stability", "--params", path, "--mu-max", "0.6").stdout.splitlines()
    rows = [x for x in text if x[:8].strip().replace(".", "").isdigit() and "flutter" in x]
    assert [("flutter*" in x) for x in rows] == [o["growth_law"] == "edge" for o in ons]
    assert any("* on the band's edge" in x for x in text)


def test_a_mode_grown_above_f_max_that_comes_into_the_band_is_said(cli, tmp_path, free_system):
    """The small brake's onset at μ_c ≈ 1.4215, 3271 Hz — of the quadrature system (direct(),
    flutter_onsets without a band) — falls in frequency as it grows: with f_max = 3265 Hz it
    starts above the band and is not listed, but at μ = 1.49 it grows below f_max (3238 Hz, the
    quadrature system's eigenvalues). `stability` must say so — JSON growing_unlisted = 1, a
    note in the text — and say nothing of the kind at f_max = 10 kHz, where it is listed."""
    from brakegen.stability import flutter_onsets

    (ref,) = [o for o in flutter_onsets(free_system.M, free_system.K0, free_system.K1, None, p_max=1.5)
              if 3200 < o.frequency_hz < 3300]
    mu = 1.49
    lam = np.linalg.eigvals(np.linalg.solve(free_system.M, free_system.K0 + mu * free_system.K1))
    s = 1j * np.sqrt(lam.astype(complex))
    s = s[s.real > 1e-6 * np.abs(s)]
    grown = [abs(x.imag) / (2 * math.pi) for x in s if 3200 < abs(x.imag) / (2 * math.pi) < ref.frequency_hz]
    assert len(grown) == 1 and ref.p < mu
    f_max = 0.5 * (grown[0] + ref.frequency_hz)  # between where it grows at μ and where it started
    for fm, unlisted in ((f_max, 1), (1e4, 0)):
        text = ritz_text(RITZ.replace("[model.ritz]\n", f"[model.ritz]\nf_max = {float(fm)!r}\n"))
        text = text.replace("friction = 0.4", f"friction = {mu}", 1)
        path = tmp_path / f"band{fm:.0f}.toml"
        path.write_text(text)
        r = cli("stability", "--params", path, "--mu-max", "1.5", "--json")
        assert r.status == 0, r.stderr
        out = json.loads(r.stdout)
        assert out["friction"] == mu
        listed = [o for o in out["onsets"] if abs(o["frequency_hz"] - ref.frequency_hz) < 1.0]
        assert len(listed) == (1 - unlisted)
        assert out["operating_point"]["growing_unlisted"] == unlisted
        note = [x for x in cli("stability", "--params", path, "--mu-max", "1.5").stdout.splitlines() if "note:" in x]
        assert len(note) == unlisted and (not note or "above f_max" in note[0])


def _thin_drum_brake():
    """A 2.3 mm drum wall under a very stiff lining (8.9e9 Pa) on short arcs (43°, 56°), free
    shoes (bench/ritz_vs_fe.py corners 3): the lining clamps the drum to the shoes, and drum
    orders far beyond 24 carry the modes below 10 kHz. Basis 0…24, 6 modes per family."""
    from brakegen import params

    text = params.reference_text_with(drum_max_order=24, shoe_modes={"symmetric": 6, "antisymmetric": 6, "rigid": True})
    b = params.loads(text, "<thin drum>")
    for shoe in ("leading", "trailing"):
        for end in ("start", "end"):
            for d in ("radial", "tangential"):
                b = b.with_value(f"{shoe}.supports.{end}.{d}", 0.0)
    b = b.with_value("leading.arc", 1.0).with_value("trailing.arc", 1.0)
    for key, value in (("leading.start", -0.19), ("trailing.start", 179.98), ("leading.arc", 42.94),
                       ("trailing.arc", 55.77), ("lining.E", 8.857e9), ("drum.wall", 0.00227)):
        b = b.with_value(key, value)
    return b


def _quadrature_frequencies(brake, N: int, n: int) -> np.ndarray:
    """μ = 0 frequencies (Hz) below f_max of ``brake`` on drum orders 0 … N and n flexural modes
    per family, assembled by Gauss–Legendre quadrature (ritz_quadrature), not the block kernels."""
    from brakegen.layout import DofLayout
    from brakegen.ritz_quadrature import assemble

    r = brake.model.ritz
    lay = DofLayout.ritz(drum_orders=range(N + 1), drum=r.drum,
                         shoe_modes={"symmetric": n, "antisymmetric": n, "rigid": r.rigid})
    s = assemble(brake, lay, friction_at=r.friction_at, supports=r.supports_dict or None)
    lam = sl.eigh(s.K0, s.M, eigvals_only=True)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
    return f[(f < r.f_max) & (f > 1.0)]


@pytest.mark.parametrize("which", ["thin drum", "reference"])
def test_a_basis_that_does_not_resolve_its_band_is_warned_of(cli, tmp_path, which):
    """`modes` warns (one stderr line, after the output, exit 0) exactly when the basis's μ = 0
    frequencies below f_max are not those of a much larger basis (drum orders 0…60, assembled
    by quadrature) to 0.1 %: the thin drum's are up to ≈ 1 % off with modes missing, the
    embedded reference brake's are converged (no warning)."""
    from brakegen import params

    b = _thin_drum_brake() if which == "thin drum" else params.reference()
    path = tmp_path / "b.toml"
    path.write_text(b.to_toml())
    r = cli("modes", "--params", path, "--json")
    assert r.status == 0
    got = np.array([m["frequency_hz"] for m in json.loads(r.stdout)["modes"] if m["frequency_hz"] > 1.0])
    n = b.model.ritz.symmetric
    ref = _quadrature_frequencies(b, 60, n + 2)
    resolved = len(got) == len(ref) and bool(np.all(np.abs(got / ref - 1) < 1e-3))
    warned = [x for x in r.stderr.splitlines() if x.startswith("brakegen modes: warning: model.ritz: the basis")]
    assert len(r.stderr.splitlines()) == len(warned) <= 1
    assert bool(warned) == (not resolved), (which, r.stderr, len(got), len(ref))
    assert resolved == (which == "reference")


def _unequal_brake(drum_max_order: int, symmetric: int, antisymmetric: int):
    """A Ritz brake whose basis is no ladder rung (different counts per family): unequal shoes
    (155° and an aluminium 45°), a stiff lining (1.5e9 Pa), f_max 7 kHz."""
    from brakegen import params

    text = params.reference_text_with(drum_max_order=drum_max_order, shoe_modes={
        "symmetric": symmetric, "antisymmetric": antisymmetric, "rigid": True})
    assert "f_max          = 10000.0" in text
    b = params.loads(text.replace("f_max          = 10000.0", "f_max          = 7000.0"), "<unequal>")
    for key, value in (("leading.start", 10.0), ("leading.arc", 155.0), ("trailing.start", 200.0),
                       ("trailing.arc", 45.0), ("trailing.E", 70e9), ("trailing.rho", 2700.0),
                       ("trailing.area", 600e-6), ("trailing.inertia", 1.2e-7), ("lining.E", 1.5e9)):
        b = b.with_value(key, value)
    return b


def _quadrature_frequencies_of(brake, orders, symmetric: int, antisymmetric: int) -> np.ndarray:
    """As :func:`_quadrature_frequencies` on any basis (drum orders, modes per family)."""
    from brakegen.layout import DofLayout
    from brakegen.ritz_quadrature import assemble

    r = brake.model.ritz
    lay = DofLayout.ritz(drum_orders=orders, drum=r.drum,
                         shoe_modes={"symmetric": symmetric, "antisymmetric": antisymmetric, "rigid": r.rigid})
    s = assemble(brake, lay, friction_at=r.friction_at, supports=r.supports_dict or None)
    lam = sl.eigh(s.K0, s.M, eigvals_only=True)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
    return f[(f < r.f_max) & (f > 1.0)]


@pytest.mark.parametrize("basis", [(6, 4, 3), (12, 10, 9)])
def test_a_basis_with_unequal_families_is_checked_too(cli, tmp_path, basis):
    """The basis check judged ladder rungs only (equal counts per family, orders 0…N): drum
    orders 0…6 with 4 symmetric and 3 antisymmetric modes put this brake's S = 2 mode 0.28 %
    above a converged basis, unwarned. Against a basis of drum orders 0…30 and 14 modes per
    family assembled by quadrature (not the block kernels): warned exactly when some μ = 0
    frequency below f_max is off by more than 0.1 % or missing."""
    b = _unequal_brake(*basis)
    path = tmp_path / "b.toml"
    path.write_text(b.to_toml())
    r = cli("modes", "--params", path, "--json")
    assert r.status == 0
    got = np.array([m["frequency_hz"] for m in json.loads(r.stdout)["modes"] if m["frequency_hz"] > 1.0])
    ref = _quadrature_frequencies_of(b, range(31), 14, 14)
    resolved = len(got) == len(ref) and bool(np.all(np.abs(got / ref - 1) < 1e-3))
    warned = [x for x in r.stderr.splitlines() if x.startswith("brakegen modes: warning: model.ritz: the basis")]
    assert len(r.stderr.splitlines()) == len(warned) <= 1
    assert bool(warned) == (not resolved), (basis, r.stderr, got, ref)
    assert resolved == (basis[0] == 12)
    if warned:
        assert "4 symmetric and 3 antisymmetric" in warned[0] and "0…9, 6 symmetric and 5 antisymmetric" in warned[0]


def test_a_study_on_a_basis_that_does_not_resolve_its_band_is_warned_of(cli, tmp_path):
    """`montecarlo` solves every design on the file's basis: the thin-drum brake's study warns
    once, as `modes` does (test above: its frequencies are ≈ 1 % off a quadrature basis 0…60)."""
    path = tmp_path / "thin.toml"
    path.write_text(_thin_drum_brake().to_toml())
    r = cli("montecarlo", "--params", path, "--scatter", "lining.E=normal:8.857e9:1%", "--samples", "2",
            "--mu-max", "0.02", "--scheduler", "synchronous", "--seed", "1", "--json")
    assert r.status == 0, r.stderr
    warned = [x for x in r.stderr.splitlines() if x.startswith("brakegen montecarlo: warning: model.ritz: the basis")]
    assert len(warned) == 1


@pytest.mark.parametrize("basis", [(6, 4, 3), (12, 10, 9)])
def test_fit_and_sensitivity_warn_of_a_basis_that_does_not_resolve_its_band(cli, tmp_path, basis):
    """`fit` and `sensitivity` report frequencies and onsets of the file's basis, so they warn
    as `modes` does: exactly when a μ = 0 frequency below f_max is more than 0.1 % off a basis
    of drum orders 0…30 and 14 modes per family assembled by quadrature, or missing."""
    b = _unequal_brake(*basis)
    path = tmp_path / "b.toml"
    path.write_text(b.to_toml())
    ref = _quadrature_frequencies_of(b, range(31), 14, 14)
    r = cli("modes", "--params", path, "--json")
    got = np.array([m["frequency_hz"] for m in json.loads(r.stdout)["modes"] if m["frequency_hz"] > 1.0])
    resolved = len(got) == len(ref) and bool(np.all(np.abs(got / ref - 1) < 1e-3))
    measured = tmp_path / "m.csv"
    measured.write_text("frequency_hz\n" + "\n".join(f"{f:.9g}" for f in got[:4]) + "\n")
    for command, args in (("fit", ["--measured", measured, "--free", "lining.E=1e8:1e10", "--starts", "0"]),
                          ("sensitivity", ["--wrt", "lining.E", "--mu-max", "0.2"])):
        r = cli(command, "--params", path, *args, "--json")
        assert r.status == 0, r.stderr
        warned = [x for x in r.stderr.splitlines() if x.startswith(f"brakegen {command}: warning: model.ritz: the basis")]
        assert len(warned) == (0 if resolved else 1), (command, r.stderr)
    assert resolved == (basis[0] == 12)
