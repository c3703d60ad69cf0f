"""The generated block kernels ``brakegen_blocks`` (NumPy and C) against independent references.

References: 50-digit mpmath of the derivation's own SymPy closed forms
(:func:`derivations.blocks.numeric.evaluate_mp`, no generated code involved) for every kind at
random points that include the coincidences (equal λ's of two modes, S = S′, tiny λ3 differences
that drive Tanhc near 0); 40-digit mpmath for the ``tanhc`` helpers of both back ends; the NumPy
module for the numbers of the compiled C (every kind, batch and scalar entry).
"""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess

import mpmath
import numpy as np
import pytest

from conftest import ROOT

PACKAGE = ROOT / "generated" / "brakegen_blocks"
CC = shutil.which("cc") or shutil.which("gcc")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]


def _tanhc_arguments():
    x = [0.0, -0.0, 5e-324, 1e-300, 1e-12, 1e-6, 9.99e-4, 1e-3, 1.0001e-3, 0.01, 0.3, 0.5, 0.5000001, 1.0,
         3.0, 19.0, 20.0, 40.0, 1e3, 1e100, 1.7e308]
    x += list(np.geomspace(1e-8, 50.0, 400))
    return np.array(x + [-v for v in x])


def _tanhc_exact(x):
    with mpmath.workdps(40):
        return mpmath.mpf(1) if x == 0 else mpmath.tanh(mpmath.mpf(x)) / mpmath.mpf(x)


def _ulps(got, exact):
    return float(abs(mpmath.mpf(got) - exact) / math.ulp(float(exact)))


def test_numpy_tanhc_against_mpmath():
    """tanh(x)/x exact at 0, within 2 ulp everywhere (series side and tanh side of 1e-3), 1/|x|
    for huge |x| (no overflow, no division or invalid warning)."""
    import brakegen_blocks

    x = _tanhc_arguments()
    with np.errstate(over="raise", divide="raise", invalid="raise"):  # underflow of x² is harmless
        got = brakegen_blocks.tanhc(x)
    worst = max(_ulps(g, _tanhc_exact(v)) for g, v in zip(got, x))
    assert worst <= 2.0, worst
    assert brakegen_blocks.tanhc(0.0) == 1.0 and brakegen_blocks.tanhc(np.inf) == 0.0


def compiled_package(tmp_path_factory, package, helper: str, opt: str = "-O2"):
    """generated/<package>/<package>.c compiled strictly (C99, -Werror) into a shared library,
    with ``double helper_<helper>(double x)`` exposing its static brakegen_<helper>."""
    if CC is None:
        pytest.skip("needs a C compiler")
    folder = tmp_path_factory.mktemp(package)
    (folder / "driver.c").write_text(f'#include "{package}.c"\n'
                                     f"double helper_{helper}(double x) {{ return brakegen_{helper}(x); }}\n")
    lib = folder / f"{package}.so"
    subprocess.run([CC, *STRICT, opt, "-ffp-contract=off", "-fPIC", "-shared", f"-I{ROOT / 'generated' / package}",
                    str(folder / "driver.c"), "-o", str(lib), "-lm"], check=True)
    return ctypes.CDLL(str(lib))


@pytest.fixture(scope="module")
def blocks_lib(tmp_path_factory):
    """brakegen_blocks.c compiled, plus a helper that exposes the static tanhc."""
    return compiled_package(tmp_path_factory, "brakegen_blocks", "tanhc")


def test_c_tanhc_against_mpmath(blocks_lib):
    f = blocks_lib.helper_tanhc
    f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double]
    x = _tanhc_arguments()
    worst = max(_ulps(f(float(v)), _tanhc_exact(v)) for v in x)
    assert worst <= 2.0, worst


# --------------------------------------------------------------------------- every kind


def _points(names, n, seed):
    """n points of the named arguments: realistic values, with coincidences in a third of them
    (slot j's λ's, S, X, Y equal to slot i's, or λ3 1e-9 apart)."""
    rng = np.random.default_rng(seed)
    lam1_i = rng.uniform(2.0, 14.0, n)
    lam1_j = np.where(np.arange(n) % 3 == 0, lam1_i, rng.uniform(2.0, 14.0, n))
    lam3_i = np.sqrt(lam1_i**2 - 2.0)
    lam3_j = np.where(np.arange(n) % 3 == 1, lam3_i + 1e-9, np.sqrt(lam1_j**2 - 2.0))
    S_i = rng.integers(1, 13, n).astype(float)
    S_j = np.where(np.arange(n) % 3 == 0, S_i, rng.integers(1, 13, n).astype(float))
    base = {
        "half_arc": rng.uniform(0.5, 1.4, n), "mid": rng.uniform(-3.2, 3.2, n), "radius": rng.uniform(0.08, 0.12, n),
        "offset": rng.uniform(0.0, 0.02, n), "drum_radius": rng.uniform(0.1, 0.15, n),
        "drum_offset": rng.uniform(-0.01, 0.0, n), "rho": rng.uniform(2e3, 8e3, n), "area": rng.uniform(1e-4, 1e-3, n),
        "E": rng.uniform(7e10, 2.1e11, n), "inertia": rng.uniform(1e-9, 1e-7, n), "S": S_i,
        "drum_rho": rng.uniform(7e3, 8e3, n), "drum_area": rng.uniform(5e-4, 2e-3, n),
        "drum_E": rng.uniform(1e11, 2e11, n), "drum_inertia": rng.uniform(1e-9, 1e-8, n),
        "lam1_i": lam1_i, "lam1_j": lam1_j, "lam3_i": lam3_i, "lam3_j": lam3_j,
        "c_i": rng.uniform(-2.0, 2.0, n), "c_j": rng.uniform(-2.0, 2.0, n), "S_i": S_i, "S_j": S_j,
        "X_i": rng.uniform(-1.0, 1.0, n), "Y_i": rng.uniform(-1.0, 1.0, n),
        "X_j": rng.uniform(-1.0, 1.0, n), "Y_j": rng.uniform(-1.0, 1.0, n),
        # the factored kinds: drum order 0 (the constant atom) and frequency 0 (S = S') included
        "order": np.where(np.arange(n) % 3 == 0, 0.0, rng.integers(1, 13, n).astype(float)),
        "frequency": np.where(np.arange(n) % 3 == 0, 0.0, rng.integers(1, 25, n).astype(float)),
    }
    # the moment kinds' shared values, consistent with the values they stand for
    h, order = base["half_arc"], base["order"]
    base.update({"sin_lam1h_i": np.sin(lam1_i * h), "cos_lam1h_i": np.cos(lam1_i * h),
                 "tanh_lam3h_i": np.tanh(lam3_i * h), "sin_order_h": np.sin(order * h),
                 "cos_order_h": np.cos(order * h), "sin_order_mid": np.sin(order * base["mid"]),
                 "cos_order_mid": np.cos(order * base["mid"])})
    return {name: base[name] for name in names}


def _kinds():
    from derivations.blocks.kinds import all_kinds

    return all_kinds()


def test_the_package_has_one_kernel_per_kind_with_its_own_arguments():
    import brakegen_blocks
    from derivations.blocks import _arg

    kinds = _kinds()
    assert list(brakegen_blocks.KERNELS) == [k.name for k in kinds]
    for k in kinds:
        sig = brakegen_blocks.SIGNATURES[k.name]
        assert sig["arguments"] == (tuple(_arg(s).name for s in k.args) or ("half_arc",)), k.name
        assert tuple(sig["outputs"]) == tuple(n for n, _ in k.outputs), k.name
        assert set(sig["zero"]) == {n for n, e in k.outputs if e == 0}, k.name


def test_every_numpy_kernel_against_50_digit_mpmath():
    """Each kind's generated NumPy function at 6 points (coincidences included) equals mpmath
    of the closed forms as derived, to ≤ 1e-12 of the largest |value| of that output."""
    import brakegen_blocks
    from derivations.blocks import _arg
    from derivations.blocks.numeric import evaluate_mp

    n = 6
    for k in _kinds():
        names = brakegen_blocks.SIGNATURES[k.name]["arguments"]
        pts = _points(names, n, seed=len(k.name))
        got = brakegen_blocks.KERNELS[k.name](*(pts[a] for a in names))
        public = {s.name: _arg(s).name for s in k.args}
        exact = [evaluate_mp(k, dps=50, **{s: repr(float(pts[p][m])) for s, p in public.items()}) for m in range(n)]
        for (name, _), values in zip(k.outputs, got):
            want = np.array([float(e[name]) for e in exact])
            assert values.shape == (n,), (k.name, name)
            scale = max(np.abs(want).max(), 1e-300)
            assert np.abs(values - want).max() <= 1e-12 * scale, (k.name, name, values, want)


def assert_c_equals_numpy(lib, module, points, rtol):
    """Every kernel of the generated ``module``: the C batch entry of ``lib`` at ``points(names,
    n)`` (n = 70, more than one C block of 64 points) within ``rtol`` of the largest |value| of
    each output of the NumPy function, and the scalar entry equal to the batch's point."""
    n = 70
    for name, f in module.KERNELS.items():
        sig = module.SIGNATURES[name]
        pts = points(sig["arguments"], n)
        ref = np.stack(f(*(pts[a] for a in sig["arguments"])), axis=1)
        x = np.ascontiguousarray(np.stack([pts[a] for a in sig["arguments"]], axis=1))
        out = np.empty((n, len(sig["outputs"])))
        batch = getattr(lib, f"brakegen_{name}_batch")
        batch.restype = None
        batch(ctypes.c_size_t(n), x.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p))
        one = np.empty(len(sig["outputs"]))
        scalar = getattr(lib, f"brakegen_{name}")
        scalar.restype = None
        scalar(x[5].ctypes.data_as(ctypes.c_void_p), one.ctypes.data_as(ctypes.c_void_p))
        scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
        assert np.all(np.abs(out - ref) <= rtol * scale), name
        np.testing.assert_array_equal(one, out[5], err_msg=name)


def test_every_c_kernel_equals_numpy(blocks_lib):
    """Every kind's C batch and scalar entries give the NumPy module's numbers (≤ 1e-13 of the
    largest |value|; the C uses its own block sin/cos/tanh, within 3 ulp)."""
    import brakegen_blocks

    assert_c_equals_numpy(blocks_lib, brakegen_blocks, lambda names, n: _points(names, n, seed=7), 1e-13)


@pytest.mark.skipif(shutil.which("g++") is None and shutil.which("c++") is None, reason="needs a C++ compiler")
def test_blocks_header_is_usable_from_cpp(tmp_path):
    cxx = shutil.which("c++") or shutil.which("g++")
    src = tmp_path / "use.cpp"
    src.write_text('#include "brakegen_blocks.h"\nint main() { double i[BRAKEGEN_ARC_RIGID_X__RIGID_X_N_INPUTS] = {0}, '
                   "o[BRAKEGEN_ARC_RIGID_X__RIGID_X_N_OUTPUTS]; brakegen_arc_rigid_x__rigid_x(i, o); "
                   "return brakegen_blocks_abi_version() == BRAKEGEN_BLOCKS_ABI_VERSION ? 0 : 1; }\n")
    subprocess.run([cxx, "-std=c++11", "-Wall", "-Wextra", "-Werror", f"-I{PACKAGE}", "-fsyntax-only", str(src)],
                   check=True)


SANITIZED = ("arc_flexural_symmetric__flexural_symmetric__radial", "arc_ring_sin__ring_cos",
             "arc_rigid_x__rigid_rotation", "circle_ring_sin", "end_flexural_antisymmetric__paper")

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "brakegen_blocks.h"

typedef void (*batch_fn)(size_t, const double *, double *);
typedef void (*scalar_fn)(const double *, double *);

/* per kind: reads n and n points of its inputs; prints the batch outputs, checks the scalar entry */
static int run(batch_fn batch, scalar_fn scalar, size_t n_in, size_t n_out)
{
    size_t n, p, k;
    double *in, *out, *one;
    if (scanf("%zu", &n) != 1) return 3;
    in = malloc(n * n_in * sizeof *in);  /* exact sizes: overruns are ASan errors */
    out = malloc(n * n_out * sizeof *out);
    one = malloc(n_out * sizeof *one);
    if (!in || !out || !one) return 4;
    for (k = 0; k < n * n_in; ++k)
        if (scanf("%la", &in[k]) != 1) return 5;
    batch(n, in, out);
    for (p = 0; p < n; ++p) {
        scalar(in + n_in * p, one);
        for (k = 0; k < n_out; ++k) {
            if (one[k] != out[n_out * p + k]) return 6;
            printf("%a\n", one[k]);
        }
    }
    free(in);
    free(out);
    free(one);
    return 0;
}

int main(void)
{
    int status = 0;
@CALLS@
    return status;
}
"""


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_c_runs_clean_under_address_and_undefined_sanitizers(tmp_path):
    """A few kinds (Tanhc, all-zero, circle, end) through a strict driver under ASan and UBSan,
    70 points each (one block of 64 and a tail): no diagnostic, the NumPy numbers."""
    import os

    import brakegen_blocks

    calls = "\n".join(
        f"    if (!status) status = run(brakegen_{k}_batch, brakegen_{k}, BRAKEGEN_{k.upper()}_N_INPUTS, "
        f"BRAKEGEN_{k.upper()}_N_OUTPUTS);" for k in SANITIZED)
    (tmp_path / "driver.c").write_text(DRIVER.replace("@CALLS@", calls))
    exe = tmp_path / "driver"
    compiled = subprocess.run(
        [CC, *STRICT, "-O0", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
         "-fno-sanitize-recover=all", f"-I{PACKAGE}", str(tmp_path / "driver.c"), str(PACKAGE / "brakegen_blocks.c"),
         "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert compiled.returncode == 0, compiled.stderr
    stdin, inputs = "", {}
    for k in SANITIZED:
        sig = brakegen_blocks.SIGNATURES[k]
        pts = _points(sig["arguments"], 70, seed=5)
        inputs[k] = x = np.stack([pts[a] for a in sig["arguments"]], axis=1)
        stdin += f"{len(x)}\n" + "\n".join(" ".join(float(v).hex() for v in row) for row in x) + "\n"
    proc = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "ASAN_OPTIONS": "detect_leaks=1", "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr[-3000:]
    values = iter(float.fromhex(v) for v in proc.stdout.split())
    for k, x in inputs.items():
        ref = np.stack(brakegen_blocks.KERNELS[k](*x.T), axis=1)
        got = np.array([next(values) for _ in range(ref.size)]).reshape(ref.shape)
        scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
        assert np.all(np.abs(got - ref) <= 1e-13 * scale), k
    assert next(values, None) is None


# --------------------------------------------------------------------------- the factored drum kinds


def _kernel(name, **values):
    import brakegen_blocks

    sig = brakegen_blocks.SIGNATURES[name]
    return dict(zip(sig["outputs"], brakegen_blocks.KERNELS[name](*(values[a] for a in sig["arguments"]))))


@pytest.mark.parametrize("shoe_field", ["radial", "paper"])
def test_factored_kinds_give_every_arc_block_with_a_drum_coordinate(shoe_field):
    """The generated factored kernels — drum_weights_<t> (a drum coordinate's gap and slip on
    sin Sφ, cos Sφ), arc_trig_integral (∫ cos kφ, ∫ sin kφ; atom products by product to sum)
    and moment_<shoe type> (∫ g·atom, ∫ w·atom, their shared sin/cos/tanh passed in) — give
    A = −∫ g_i g_j and B = ∫ w_i g_j of every arc kind with a drum coordinate (drum × drum,
    shoe × drum, drum × shoe) = the proved-accurate Gauss–Legendre quadrature of the
    definitions in tests/test_blocks.py (NumPy fields written from SPEC, not the derivation),
    to 1e-12 ∫|f| (for B with the slip's terms in absolute value), at 10⁴ random points holding every coincidence (λ1 = S exactly and 1e-9
    off, S = S′, breathing S = 0, λ1 = 1 against rigid motion)."""
    from test_blocks import POINTS, _coincide, _draw, _fields, _forms, _integrate, _nodes_for, _rule

    from derivations.blocks.fields import ARC_TYPES, DRUM_TYPES

    rng = np.random.default_rng(20261217 + len(shoe_field))
    p = _coincide(rng, _draw(rng, POINTS))
    n = _nodes_for(2 * 17.0 * p["h"])
    psi, wt = _rule(p, n)
    fields = {(t, s): _fields(t, s, p, psi, (psi, wt), shoe_field) for t in ARC_TYPES for s in "ij"}
    h = p["h"]

    def order(t, s):
        return np.zeros_like(h) if t == "breathing" else p[f"S_{s}"]

    def weights(t, s):
        w = _kernel(f"drum_weights_{t}", drum_radius=p["R_d"], drum_offset=p["e_d"], S_i=p[f"S_{s}"],
                    X_i=p[f"X_{s}"], Y_i=p[f"Y_{s}"], half_arc=h)
        return {f: {a: np.broadcast_to(w[f"{f}_on_{a}"], h.shape) for a in ("sin", "cos")} for f in ("gap", "slip")}

    def trig(k):  # ∫ cos kφ, ∫ sin kφ over the arc for a signed integer k
        t = _kernel("arc_trig_integral", half_arc=h, mid=p["P"], frequency=np.abs(k))
        return t["int_cos"], np.sign(k) * t["int_sin"]

    def product(a, Sa, b, Sb):  # ∫ a(Sa φ) b(Sb φ) over the arc
        (cm, sm), (cp, sp_) = trig(Sa - Sb), trig(Sa + Sb)
        return {("cos", "cos"): 0.5 * (cm + cp), ("sin", "sin"): 0.5 * (cm - cp),
                ("sin", "cos"): 0.5 * (sp_ + sm), ("cos", "sin"): 0.5 * (sp_ - sm)}[a, b]

    def moments(t, s, S):
        name = "moment_" + t + (f"__{shoe_field}" if t.startswith("flexural") else "")
        l1, l3 = p[f"lam1_{s}"], p[f"lam3_{s}"]
        return _kernel(name, half_arc=h, mid=p["P"], radius=p["R"], offset=p["e"], lam1_i=l1, lam3_i=l3,
                       c_i=p[f"c_{s}"], order=S, sin_lam1h_i=np.sin(l1 * h), cos_lam1h_i=np.cos(l1 * h),
                       tanh_lam3h_i=np.tanh(l3 * h), sin_order_h=np.sin(S * h), cos_order_h=np.cos(S * h),
                       sin_order_mid=np.sin(S * p["P"]), cos_order_mid=np.cos(S * p["P"]))

    atoms = ("sin", "cos")
    count = 0
    for ti in ARC_TYPES:
        for tj in ARC_TYPES:
            if ti not in DRUM_TYPES and tj not in DRUM_TYPES:
                continue
            if ti in DRUM_TYPES and tj in DRUM_TYPES:
                wi, wj, Si, Sj = weights(ti, "i"), weights(tj, "j"), order(ti, "i"), order(tj, "j")
                A = -sum(wi["gap"][a] * wj["gap"][b] * product(a, Si, b, Sj) for a in atoms for b in atoms)
                B = sum(wi["slip"][a] * wj["gap"][b] * product(a, Si, b, Sj) for a in atoms for b in atoms)
            elif tj in DRUM_TYPES:
                wj, m = weights(tj, "j"), moments(ti, "i", order(tj, "j"))
                A = -sum(wj["gap"][b] * m[f"gap_{b}"] for b in atoms)
                B = sum(wj["gap"][b] * m[f"slip_{b}"] for b in atoms)
            else:
                wi, m = weights(ti, "i"), moments(tj, "j", order(ti, "i"))
                A = -sum(wi["gap"][a] * m[f"gap_{a}"] for a in atoms)
                B = sum(wi["slip"][a] * m[f"gap_{a}"] for a in atoms)
            fi, fj = fields[ti, "i"], fields[tj, "j"]
            ref = _integrate(_forms(fi, fj, p), p, wt, n)
            # the slip v + (e/R)(v − u′) of the row can itself be a small difference of its
            # terms (at one point of these 10⁴ it is 7e-5 of them): B's scale takes them apart
            eps = np.abs(p["e_d"] / p["R_d"] if ti in DRUM_TYPES else p["e"] / p["R"])[:, None]
            terms = np.abs(fi["v"].val) * (1 + eps) + eps * np.abs(fi["u1"].val)
            terms_l1 = (np.broadcast_to(terms * np.abs(fj["gap"].val), wt.shape) * wt).sum(-1)
            for name, got in (("A", A), ("B", B)):
                value, l1, bound = ref[name]
                scale = l1 if name == "A" else np.maximum(l1, terms_l1)
                assert np.all((bound <= 1e-14 * l1) | (l1 == 0)), (ti, tj, name, "nodes not proved enough")
                err = np.abs(got - value)
                w = int(np.argmax(err / np.maximum(scale, 1e-300)))
                assert np.all(err <= 1e-12 * scale + 1e-300), (
                    f"{ti} x {tj} {name}: {err[w] / scale[w]:.2e} of int|f| at "
                    + ", ".join(f"{k}={v[w]!r}" for k, v in p.items()) + f"; {got[w]!r} vs {value[w]!r}")
            count += 1
    assert count == 2 * len(ARC_TYPES) * len(DRUM_TYPES) - len(DRUM_TYPES) ** 2
