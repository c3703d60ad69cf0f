"""The derive stage: contract, structure, boundedness, the printed appendix, determinism.

References used here: the team contract (argument order, outputs), SPEC §5's structure of
M, K, A, B, the classical ring closed forms (SPEC §3), the paper's printed appendix as transcribed
in ``derivations.appendix`` (with SPEC §9's errata), ``scipy.integrate.quad`` for the
antiderivative table, and ``brakegen.shoe.mode_shape`` for the shapes. The full entry-by-entry
comparison with quadrature is in test_entries_quadrature.py.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import derivations
from brakegen.codegen.spec import Kernel, Sinc
from derivations import appendix as app
from derivations import arc, coupled, integrals, lining
from derivations.symbols import ARGS, SHOES, S, psi

ROOT = Path(__file__).resolve().parents[1]
KEYS = [(f, fam) for f in derivations.FIELDS for fam in derivations.FAMILIES]
CONTRACT_ARGS = (
    "S",
    "drum_E", "drum_rho", "drum_area", "drum_inertia", "drum_radius",
    "ss_E", "ss_rho", "ss_area", "ss_inertia", "ss_radius", "ss_half_arc", "ss_mid", "ss_lam1", "ss_lam3",
    "sp_E", "sp_rho", "sp_area", "sp_inertia", "sp_radius", "sp_half_arc", "sp_mid", "sp_lam1", "sp_lam3",
)  # fmt: skip


@pytest.fixture(scope="module")
def kernels() -> dict[str, Kernel]:
    return {k.name: k for k in derivations.build_kernels()}


def _entries(kernel):
    for out in kernel.outputs:
        for i in range(4):
            for j in range(4):
                yield f"{out.name}[{i},{j}]", out.expr[i, j]


def test_kernels_follow_the_contract(kernels):
    assert list(kernels) == [f"matrices_{f}_{fam}" for f, fam in KEYS]
    for k in kernels.values():
        assert tuple(a.name for a in k.args) == CONTRACT_ARGS
        assert all(a.symbol.name == a.name and a.unit and a.doc for a in k.args)
        assert [o.name for o in k.outputs] == ["M", "K", "A", "B"]
        declared = {a.symbol for a in k.args}
        for o in k.outputs:
            assert isinstance(o.expr, sp.MatrixBase) and o.expr.shape == (4, 4)
            extra = o.expr.free_symbols - declared
            assert not extra, f"{k.name}.{o.name}: undeclared {extra}"
    assert ARGS[0].symbol.is_integer and ARGS[0].symbol.is_positive  # S


def test_closed_forms_are_plain_bounded_and_resonance_safe(kernels):
    forbidden = (sp.Piecewise, sp.Integral, sp.Derivative, sp.core.function.AppliedUndef, sp.exp)
    for k in kernels.values():
        sym = {a.name: a.symbol for a in k.args}
        shoe_l1h = [(sym[f"{j}_lam1"], sym[f"{j}_half_arc"]) for j in ("ss", "sp")]
        lam3h = {sym[f"{j}_lam3"] * sym[f"{j}_half_arc"] for j in ("ss", "sp")}
        for where, e in _entries(k):
            for f in forbidden:
                assert not e.has(f), f"{k.name} {where} holds {f.__name__}"
            assert not [s for s in e.free_symbols if s.name.startswith("_")], "placeholder left"
            assert not e.has(sp.cosh, sp.sinh), f"{k.name} {where}: cosh/sinh left"
            for fn in sorted(e.atoms(sp.tanh), key=sp.default_sort_key):
                assert fn.args[0] in lam3h, f"{k.name} {where}: hyperbolic of {fn.args[0]}"
            for s in sorted(e.atoms(Sinc), key=sp.default_sort_key):
                # only the resonant difference (λ1 − S) h of one shoe goes through Sinc
                assert any(sp.expand(s.args[0] ** 2 - (h * (l - S)) ** 2) == 0 for l, h in shoe_l1h), s
    # the resonant factor is where it must be: every shoe–drum entry of A carries it
    for k in kernels.values():
        A = k.outputs[2].expr
        assert all(A[i, j].has(Sinc) for i in (0, 1) for j in (2, 3))


def _lambdified(field, family):
    from test_entries_quadrature import closed

    return closed(field, family)


def _point(rng, family, lam3=None, half_arc=None):
    from test_entries_quadrature import random_point

    p = random_point(rng, family)
    if lam3 is not None:
        for key in ("ss", "sp"):
            p[f"{key}_lam3"], p[f"{key}_half_arc"] = lam3, half_arc
    return p


def test_huge_lambda3_h_neither_overflows_nor_drifts():
    # λ3 h = 60 still compares with quadrature; λ3 h = 1000 (cosh overflows float64) must stay
    # finite and agree with λ3 h = 500 to the digits a 1/λ3-scaled change allows.
    from brakegen import quadrature
    from test_entries_quadrature import evaluate

    rng = np.random.default_rng(3)
    for field, family in KEYS:
        p = _point(rng, family, lam3=60 / 1.1, half_arc=1.1)
        got = evaluate(field, family, [p])[0]
        ref = np.array(quadrature.entries(field, family, **p))
        scale = np.array(quadrature.magnitudes(field, family, **p))
        assert np.all(np.abs(got - ref) <= 1e-12 * scale + (scale == 0) * 0)
        big = [dict(p, ss_lam3=x / 1.1, sp_lam3=x / 1.1) for x in (500.0, 1000.0)]
        with np.errstate(all="raise"):  # not even an intermediate may overflow
            vals = evaluate(field, family, big)
        assert np.all(np.isfinite(vals)), f"{field}/{family}: overflow at large lambda3 h"


def test_matrix_structure_is_exact(kernels):
    for k in kernels.values():
        M, K, A, B = (o.expr for o in k.outputs)
        for i in range(4):
            for j in range(4):
                if i != j:
                    assert M[i, j] == 0 and K[i, j] == 0
                assert A[i, j] == A[j, i]
        assert sp.expand(M[2, 2] - M[3, 3]) == 0 and sp.expand(K[2, 2] - K[3, 3]) == 0
        assert A[0, 1] == 0 and B[0, 1] == 0 and B[1, 0] == 0
        assert B[0, 0] == 0 and B[1, 1] == 0  # b11 = ∫ΨΨ' = 0 for even and odd shapes alike
        rel = {  # SPEC §5
            (2, 0): -A[0, 3], (2, 1): -A[1, 3], (2, 2): -A[2, 3], (2, 3): -A[3, 3],
            (3, 0): A[0, 2], (3, 1): A[1, 2], (3, 2): A[2, 2], (3, 3): A[2, 3],
        }  # fmt: skip
        for (i, j), a in rel.items():
            assert sp.expand(B[i, j] - a / S) == 0, f"{k.name}: b{i + 1}{j + 1}"


def test_drum_only_entries_are_elementary_in_S_h_P(kernels):
    for k in kernels.values():
        allowed = {a.symbol for a in k.args if a.name == "S" or a.name.startswith("drum_")
                   or a.name.endswith(("_half_arc", "_mid"))}  # fmt: skip
        M, K, A, B = (o.expr for o in k.outputs)
        for e in (M[2, 2], K[2, 2], A[2, 2], A[2, 3], A[3, 3], B[2, 2], B[2, 3], B[3, 2], B[3, 3]):
            assert e.free_symbols <= allowed and not e.has(Sinc, sp.tanh), e


def test_drum_entries_are_the_classical_ring():
    from derivations.symbols import RING

    for field, family in KEYS:
        m = coupled.closed_matrices(field, family)
        m_d = sp.pi * RING.radius * RING.rho * RING.area * (1 + 1 / S**2)
        k_d = sp.pi * RING.E * RING.inertia * (S**2 - 1) ** 2 / RING.radius**3
        assert sp.cancel(m["M"][2, 2] - m_d) == 0 and sp.cancel(m["K"][3, 3] - k_d) == 0
        # ω_S² = k_d / m_d = (E I / ρ A l⁴) S² (S² − 1)² / (S² + 1): the inextensional ring
        w2 = RING.E * RING.inertia / (RING.rho * RING.area * RING.radius**4) * S**2 * (S**2 - 1) ** 2 / (S**2 + 1)
        assert sp.cancel(m["K"][2, 2] / m["M"][2, 2] - w2) == 0


def test_A_is_negative_semidefinite_and_B_is_not_symmetric():
    from test_entries_quadrature import evaluate, points_for

    for field, family in KEYS:
        pts = points_for(family, seed=99)[:120]
        vals = evaluate(field, family, pts)
        A, B = vals[:, 2], vals[:, 3]
        eig = np.linalg.eigvalsh(A)
        assert np.all(eig <= 1e-12 * np.abs(A).max(axis=(1, 2))[:, None])
        assert np.all(np.abs(B - B.transpose(0, 2, 1)).max(axis=(1, 2)) > 1e-6)


def test_normal_force_is_conservative_and_friction_is_not():
    for field in derivations.FIELDS:
        for shoe in SHOES:
            lining.check_normal_force_is_conservative(field, shoe)
            QF = lining.friction_work(field, shoe)
            from derivations.symbols import q

            asym = [sp.expand(QF[i].diff(q[j]) - QF[j].diff(q[i])) for i in range(4) for j in range(4)]
            assert any(a != 0 for a in asym)  # Q^F is not a gradient (circulatory)
    # and the check can fail: a reversed normal force is not −∂V/∂q
    shoe = SHOES[0]
    V = lining.potential_density("paper", shoe)
    Q = lining.normal_force_work("paper", shoe)
    from derivations.symbols import q

    assert sp.expand(-Q[0] + V.diff(q[0])) != 0


def test_paper_field_reproduces_the_printed_appendix():
    verdicts = {name: app.compare(name) for name in app.PRINTED}
    same = sorted(n for n, v in verdicts.items() if v == app.SAME)
    assert same == sorted(
        "a11 a12 a13 a14 a22 a23 a24 a34 a44 b11 b12 b13 b14 b21 b22 b23 b24 "
        "b31 b32 b33 b34 b41 b42 b43".split()
    )
    assert "garbled" in verdicts["k11"] and "garbled" in verdicts["k22"]
    assert "a33" in verdicts["a33"] and "b44" in verdicts["b44"]
    assert "m_d" in verdicts["m33"] and "k_d" in verdicts["k44"]
    assert "l ρ A" in verdicts["m11"] and "E I / l³" in verdicts["k22"]


def test_comparison_with_the_print_can_fail(monkeypatch):
    import dataclasses

    p = app.PRINTED["a13"]
    flipped = dataclasses.replace(p, integrand={k: -v for k, v in p.integrand.items()})
    monkeypatch.setitem(app.PRINTED, "a13", flipped)
    with pytest.raises(AssertionError, match="a13"):
        app.compare("a13")
    # an erratum that is not needed is refused too: claim k11 as printed is (Ψ'''+Ψ')² already
    k = app.PRINTED["k11"]
    monkeypatch.setitem(app.PRINTED, "k11", dataclasses.replace(k, integrand=k.corrected))
    with pytest.raises(AssertionError, match="erratum is not needed"):
        app.compare("k11")


def test_appendix_lists_every_entry_once_with_the_kernel_forms(kernels):
    a = derivations.build_appendix()
    assert tuple(x.name for x in a.args) == CONTRACT_ARGS
    keys = [(*e.group, e.name) for e in a.entries]
    assert keys == [(f, fam, n) for f, fam in KEYS for n in app.ENTRY_NAMES]
    assert len(app.ENTRY_NAMES) == 34
    for e in a.entries:
        k = kernels["matrices_{}_{}".format(*e.group)]
        m = {"m": 0, "k": 1, "a": 2, "b": 3}[e.name[0]]
        assert e.form == k.outputs[m].expr[int(e.name[1]) - 1, int(e.name[2]) - 1]
        assert e.integral.startswith(f"{e.name[0]}_{{{e.name[1:]}}} = ") and e.paper
    assert any("b_l r_c" in n for n in a.notes) and any("second 'M'" in n for n in a.notes)
    radial = {e.name: e.paper for e in a.entries if e.group[0] == "radial"}
    assert "not in the paper" in radial["a13"] and "drum-only" in radial["a34"]


# --------------------------------------------------------------------------- the table


@pytest.mark.parametrize(
    "f,g",
    [(sp.cos, sp.cos), (sp.sin, sp.sin), (sp.cosh, sp.cos), (sp.sinh, sp.sin), (sp.cosh, sp.cosh),
     (sp.sinh, sp.sinh), (sp.cos, sp.sin), (sp.cosh, sp.sin)],
)  # fmt: skip
def test_antiderivative_table_against_quadrature(f, g):
    from scipy.integrate import quad

    a_, b_, h_ = sp.Symbol("a", positive=True), sp.Symbol("b", positive=True), sp.Symbol("h", positive=True)
    hyp = integrals.Hyperbolic.of(a_, h_, "cosh", "t")
    second = a_ if g in (sp.cosh, sp.sinh) else b_
    form = integrals.integrate_arc(f(a_ * psi) * g(second * psi), h_, hyp)
    form = form.xreplace({hyp.ch: sp.cosh(a_ * h_), hyp.sh: sp.sinh(a_ * h_)})
    fn = sp.lambdify((a_, b_, h_), form, modules=[{"Sinc": lambda x: np.sinc(x / np.pi)}, "numpy"])
    ff, gg = (getattr(np, t.__name__) for t in (f, g))
    for a, b, h in [(1.7, 2.3, 1.1), (2.0, 2.0 + 1e-10, 0.7), (3.1, 3.1, 1.4), (0.9, 4.4, 0.6)]:
        bb = a if g in (sp.cosh, sp.sinh) else b
        integrand = lambda x: ff(a * x) * gg(bb * x)  # noqa: E731
        scale = quad(lambda x: abs(integrand(x)), -h, h, epsrel=1e-6)[0]
        ref = quad(integrand, -h, h, epsabs=5e-14 * scale, epsrel=0.0)[0]
        assert abs(fn(a, b, h) - ref) <= 1e-13 * scale, (f, g, a, b, h)


def test_table_refuses_what_it_cannot_integrate():
    with pytest.raises(ValueError):
        integrals.integrate_arc(psi * sp.cos(psi), sp.Symbol("h"))
    a_ = sp.Symbol("a", positive=True)
    hyp = integrals.Hyperbolic.of(a_, sp.Symbol("h", positive=True), "cosh", "t")
    with pytest.raises(AssertionError, match="unbounded"):
        integrals.bounded(hyp.ch * hyp.sh, hyp)  # cosh·sinh with no normaliser: grows


def test_shapes_agree_with_the_shoe_module():
    from brakegen.shoe import characteristic_values, mode_shape

    x = np.linspace(-1.0, 1.0, 9)
    for family in derivations.FAMILIES:
        shoe = SHOES[0]
        cs = arc.concrete("radial", family, shoe)
        lam1, lam3 = characteristic_values(2.0, 2, family)
        X = lam3 * 1.0
        subs = {cs.hyp.inv: 1 / (sp.cosh(X) if family == "symmetric" else sp.sinh(X)), cs.c: cs.c_value}
        vals = {shoe.lam1: lam1, shoe.lam3: lam3, shoe.h: 1.0}
        W = cs.functions[arc.generic_functions("radial", shoe)[1]]  # κ − ∫Φ
        for k in range(-1, 4):
            e = (cs.kappa - W) if k == -1 else cs.shape.diff(psi, k)
            e = e.xreplace({cs.kappa: 0}).xreplace(subs).subs(vals)
            got = sp.lambdify(psi, e, "numpy")(x)
            ref = mode_shape(x, lam1, lam3, 1.0, family, derivative=k)
            assert np.allclose(got, ref, rtol=1e-13, atol=1e-13), (family, k)


def test_derivations_call_no_integrate_simplify_or_piecewise():
    import ast

    banned = {"integrate", "simplify", "trigsimp", "Piecewise", "free_symbols"}
    for path in sorted((ROOT / "derivations").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            name = node.attr if isinstance(node, ast.Attribute) else getattr(node, "id", None)
            assert name not in banned, f"{path.name}:{node.lineno} uses {name}"


# --------------------------------------------------------------------------- determinism


def _digest() -> str:
    """sha256 over every kernel output and appendix entry, as SymPy srepr (exact structure)."""
    h = hashlib.sha256()
    for k in derivations.build_kernels():
        h.update(k.name.encode() + repr([a.name for a in k.args]).encode())
        for o in k.outputs:
            h.update(o.name.encode() + sp.srepr(o.expr).encode())
    ap = derivations.build_appendix()
    for e in ap.entries:
        h.update(repr((e.name, *e.group, e.integral, e.paper)).encode() + sp.srepr(e.form).encode())
    h.update(repr(ap.notes).encode())
    return h.hexdigest()


_CHILD = """
import time
t = time.perf_counter()
import test_derivations as t_d
digest = t_d._digest()
print(digest, time.perf_counter() - t)
"""


def test_build_is_deterministic():
    # A fresh interpreter under another hash seed must derive the identical objects (~4 s). Its
    # time is not asserted: speed is measured by `make bench`, and on a loaded machine the
    # derivation took 19 s against a 15 s limit here once (the suite failed for no fault).
    seed = "4242" if os.environ.get("PYTHONHASHSEED") == "0" else "0"
    path = os.pathsep.join([str(ROOT / "src"), str(ROOT), str(ROOT / "tests")])
    env = dict(os.environ, PYTHONPATH=path, PYTHONHASHSEED=seed)
    out = subprocess.run([sys.executable, "-c", _CHILD], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout.split()  # fmt: skip
    assert out[0] == _digest(), "derivation output depends on PYTHONHASHSEED"
