"""The answers of every path on unusual but valid brakes, each judged by an independent computation.

bench/hostile_inputs.py checks that hostile input is refused or answered without a traceback;
bench/ritz_onset_hostile.py checks the Ritz `stability` onsets. This checks that the *other*
paths give the right numbers on brakes drawn from the corners a user reaches with valid files
(arcs 40–170° on unequal shoes, lining moduli 1e6 … 3e10 Pa, damping ratios up to 0.3 per
component, shoe mode orders 1–5, both fields, families and rotations, friction of either sign;
Ritz: small bases, supports free to stiff):

- ``paper onsets``: ``brakegen stability`` (analysis.critical_friction) against the dense scan
  (stability.solvers "dense"), a disagreement settled by the balanced eigenvalues at μ(1 ∓ 1e-7)
  (bench/ritz_onset_hostile.judge); μ_c = 0 only where the brake grows at once (the issue that
  started the audit: "μ_c = 0 for stable brakes, any damping");
- ``sweep``: every grid point of ``brakegen sweep`` (CLI, JSON) — friction lists that cross
  zero and sit at μ_c(1 ∓ 1e-3) of each onset, a fast lining axis, a slow axis — against the
  eigenvalues of the generalised state-space pencil (scipy.linalg.eig(A, B), no M⁻¹; the band
  of stability.band), and the point's verdict against ``brakegen stability`` of its file (stable
  below the first onset, growing just past each onset);
- ``montecarlo``: the per-design results of the batched study paths (studies.paper_batch /
  ritz_batch.evaluate, and one whole ``brakegen montecarlo`` run with ``--mu`` crossing zero)
  against the single-brake path on each design's own file, for designs at μ_c(1 ∓ 1e-6), with
  zero friction, with an onset just inside or outside ``--mu-max``, damping to 0.3;
- ``sensitivity``: dμ_c/dp and df/dp of ``brakegen sensitivity`` against central differences
  of the onsets themselves (two steps, Richardson), damped and undamped, an onset near f_max;
- ``fit``: ``brakegen fit`` on frequencies it cannot fit must say so (or fit them: its printed
  frequencies then checked against ``brakegen modes`` of the fitted file); ``fit recovery``: on
  exact frequencies made at a drawn value of one key, that value back;
- ``convergence/report``: one table entry of ``brakegen convergence --json`` and of the report's
  critical-friction table against a direct computation.

Run alone: ``PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/hostile_answers.py
[SIZE] [SEED] [CHECK]`` (default size 1, seed 1, every check: ≈ 4 min on one core; CHECK a
part of a check's name, e.g. ``sweep``). Exit status 1 on any disagreement.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import sys
import tempfile
import time
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np

MU_MAX = 2.0


class Check:
    """Cases, agreements, cases at a verdict's edge (not judged: within 2× of the band), and the
    disagreements with the case's parameters."""

    def __init__(self, name: str):
        self.name, self.cases, self.agree, self.edge, self.settled, self.bad = name, 0, 0, 0, 0, []
        self.why: dict[str, int] = {}

    def add(self, ok: bool, desc: str = "", edge: bool = False, settled: bool = False, why: str = "") -> bool:
        """One case: ``settled`` — an agreement only after a third computation (``why``)."""
        self.cases += 1
        if ok and settled and not edge:
            self.settled += 1
            self.why[why] = self.why.get(why, 0) + 1
        if edge:
            self.edge += 1
        elif ok:
            self.agree += 1
        else:
            self.bad.append(desc)
        return ok

    def line(self) -> str:
        out = f"{self.name}: {self.cases} cases, {self.agree} agree" + \
              (f" ({self.settled} of them settled by a third computation: "
               + ", ".join(f"{v} {k}" for k, v in self.why.items()) + ")" if self.settled else "") + \
              (f", {self.edge} not judged (at a verdict's edge)" if self.edge else "") + f", {len(self.bad)} disagree"
        for d in self.bad[:12]:
            out += "\n    " + d
        return out


# ---------------------------------------------------------------------------------------------
# brakes


def _placement(rng) -> dict:
    """Unequal arcs 40–170° (narrowed first, so that no intermediate placement overlaps: the
    keys with a trailing space set the arcs last), the leading start ±30°, the trailing shoe
    anywhere in the gap, and a lining modulus 1e6…3e10 Pa (log-uniform) — the values of a draw
    in the order ``Brake.with_value`` takes them."""
    la, ta = rng.uniform(40.0, 170.0, 2)
    ls = rng.uniform(-30.0, 30.0)
    gap = 360.0 - la - ta
    if gap < 0:
        ta, gap = 360.0 - la - 5.0, 5.0
    return {"leading.arc": 1.0, "trailing.arc": 1.0, "leading.start": ls,
            "trailing.start": ls + la + rng.uniform(0.0, gap), "leading.arc ": la, "trailing.arc ": ta,
            "lining.E": float(np.exp(rng.uniform(np.log(1e6), np.log(3e10))))}


def _damping(rng) -> dict:
    """The damping ratios of a draw: undamped, every component damped, or one component only
    (a third each), ζ log-uniform 1e-3…0.3."""
    style = int(rng.integers(0, 3))  # undamped, all damped, one component damped
    one = int(rng.integers(0, 3))
    out = {}
    for i, part in enumerate(("drum", "leading", "trailing")):
        z = float(10 ** rng.uniform(-3, math.log10(0.3)))
        out[f"model.damping.{part}"] = 0.0 if style == 0 or (style == 2 and i != one) else z
    return out


def draw_paper(rng: np.random.Generator):
    """One unusual paper-basis brake (a validated Brake), or None when the draw is refused."""
    from brakegen import params
    from brakegen.assembly import assemble
    from brakegen.errors import InputError

    b = params.reference("paper")
    values = {**_placement(rng),
              "model.order": int(rng.integers(1, 6)),
              "model.field": str(rng.choice(["radial", "paper"])),
              "model.family": str(rng.choice(["symmetric", "antisymmetric"])),
              "model.method": str(rng.choice(["exact", "exact", "improved", "okamura"])),
              "model.rotation": str(rng.choice(["forward", "reverse"])),
              "model.friction": float(rng.uniform(-1.0, 1.0)),
              "model.drum_orders": sorted(int(s) for s in rng.choice(np.arange(2, 9), 3, replace=False))}
    for shoe in ("leading", "trailing"):
        for key in ("E", "inertia", "area"):
            if rng.uniform() < 0.4:
                values[f"{shoe}.{key}"] = b.value(f"shoe.{key}") * float(np.exp(rng.uniform(np.log(0.3), np.log(3))))
    values.update(_damping(rng))
    try:
        for key, value in values.items():
            b = b.with_value(key.strip(), value)
        assemble(b)
    except InputError:
        return None
    return b


def draw_ritz(rng: np.random.Generator):
    """One unusual Ritz brake on a small basis (n ≲ 40; f_max in its file), or None."""
    import re

    from brakegen import params
    from brakegen.errors import InputError

    text = params.reference_text_with(
        drum_max_order=int(rng.integers(2, 6)),
        shoe_modes={"symmetric": int(rng.integers(0, 4)), "antisymmetric": int(rng.integers(0, 4)),
                    "rigid": bool(rng.uniform() > 0.1)},
        friction_at=str(rng.choice(["surface", "neutral"])), drum=str(rng.choice(["extensible", "inextensible"])))
    f_max = float(rng.choice([3000.0, 6000.0, 10000.0]))
    text = re.sub(r"(?m)^f_max\s*=.*$", f"f_max = {f_max!r}", text)
    try:
        b = params.loads(text, "<unusual Ritz brake>")
    except InputError:
        return None
    values = {**_placement(rng),
              "model.rotation": str(rng.choice(["forward", "reverse"])),
              "model.friction": float(rng.uniform(-1.0, 1.0))}
    for shoe in ("leading", "trailing"):
        for key in ("E", "inertia", "area"):
            if rng.uniform() < 0.4:
                values[f"{shoe}.{key}"] = b.value(f"{shoe}.{key}") * float(np.exp(rng.uniform(np.log(0.3), np.log(3))))
        for end in ("start", "end"):
            for spring in ("radial", "tangential"):
                u = rng.uniform()
                values[f"{shoe}.supports.{end}.{spring}"] = 0.0 if u < 0.4 else float(10 ** rng.uniform(3, 12))
    values.update(_damping(rng))
    try:
        for key, value in values.items():
            b = b.with_value(key.strip(), value)
    except InputError:
        return None
    return b


def describe(b) -> str:
    """The parameters that make a brake unusual, in one line (enough to rebuild it with its seed)."""
    m = b.model
    d = m.damping
    parts = [f"arcs {b.value('leading.arc'):.1f}/{b.value('trailing.arc'):.1f} at {b.value('leading.start'):.1f}/"
             f"{b.value('trailing.start'):.1f}", f"lining.E {b.value('lining.E'):.3g}",
             f"zeta {d.drum:.3g}/{d.leading:.3g}/{d.trailing:.3g}", f"mu {m.friction:.3g} {m.rotation}"]
    if m.basis == "paper":
        parts.append(f"{m.field}/{m.family}/order {m.order}/{m.method}, S {list(m.drum_orders)}")
    else:
        r = m.ritz
        parts.append(f"ritz 0..{max(r.drum_orders)} {r.drum}, modes {r.symmetric}/{r.antisymmetric}"
                     f"{'+rigid' if r.rigid else ''}, {r.friction_at}, f_max {r.f_max:g}")
    return "; ".join(parts)


# ---------------------------------------------------------------------------------------------
# the independent computations


def pencil_eigs(M, K, C) -> np.ndarray:
    """Every s of (s² M + s C + K) x = 0, computed here and nowhere else: M = LLᵀ (Cholesky),
    Â = L⁻¹KL⁻ᵀ, Ĉ = L⁻¹CL⁻ᵀ; undamped s = ±i√λ(Â), damped the eigenvalues of
    [[0, ω0 I], [−Â/ω0, −Ĉ]] with ω0 = √(mean |diag Â|) (both blocks O(ω0): balanced, unlike
    the sweep's M⁻¹K or the dense scan's state matrix — a generalised pencil without scaling was
    tried and lost σ to 1e-4·|s| near a coalescence, and failed to converge on a stiff lining)."""
    import scipy.linalg as sl

    n = M.shape[0]
    L = np.linalg.cholesky(0.5 * (M + M.T))
    Li = sl.solve_triangular(L, np.eye(n), lower=True)
    A = Li @ K @ Li.T
    if C is None:
        r = 1j * np.sqrt(sl.eigvals(A).astype(complex))
        return np.concatenate([r, -r])
    w0 = math.sqrt(float(np.mean(np.abs(np.diag(A))))) or 1.0
    S = np.zeros((2 * n, 2 * n))
    S[:n, n:] = w0 * np.eye(n)
    S[n:, :n] = -A / w0
    S[n:, n:] = -(Li @ C @ Li.T)
    return sl.eigvals(S)


def ref_growth(M, K, C, band_hz: float | None = None):
    """(largest normalised growth g — the verdict —, the largest σ, its Hz, the runner-up σ)
    among the modes in the band (|Im s| < 2π·band_hz)."""
    from brakegen.stability.band import normalised_growth

    s = pencil_eigs(M, K, C)
    inside = np.ones(s.shape, bool) if band_hz is None else np.abs(s.imag) < 2 * math.pi * band_hz
    if not inside.any():
        return -math.inf, -math.inf, math.nan, -math.inf
    g = normalised_growth(s)[inside]
    si = s[inside]
    k = int(np.argmax(si.real))
    sig = np.sort(si.real[si.imag >= 0])  # one of each conjugate pair: the runner-up is another mode
    second = float(sig[-2]) if sig.size > 1 else -math.inf
    # (σ of a mode far below the top of the spectrum carries ~1e-11·max|s| of round-off in the
    # unbalanced state matrix the sweeps solve: the comparisons allow 1e-10·max|s| absolute)
    ref_growth.top = float(np.max(np.abs(s)))
    return float(np.max(g)), float(si[k].real), abs(float(si[k].imag)) / (2 * math.pi), second


def condensed(M, K0, K1, C):
    """The system without the coordinates no force depends on (zero columns of K0, K1 and C — a
    free shoe's rotation about the drum centre: an exact s = 0 drift, no growth): the rows of a
    free coordinate f give ẍ_f = −M_ff⁻¹(M_fr ẍ_r + C_fr ẋ_r + K_fr x_r), substituted into the
    others' rows (X′ = X_rr − M_rf M_ff⁻¹ X_fr for X = M, K0, K1, C)."""
    stiff = np.abs(K0) + np.abs(K1) + (0 if C is None else np.abs(C))
    free = np.flatnonzero(stiff.sum(axis=0) == 0)
    if not free.size:
        return M, K0, K1, C
    r = np.setdiff1d(np.arange(M.shape[0]), free)
    G = np.linalg.solve(M[np.ix_(free, free)].T, M[np.ix_(r, free)].T).T

    def red(X):
        return X[np.ix_(r, r)] - G @ X[np.ix_(free, r)]
    return red(M), red(K0), red(K1), None if C is None else red(C)


def verdict(g: float):
    """(growing, at the edge): growing is g > NEUTRAL; within 2× of it the verdict is not judged."""
    from brakegen.stability.band import NEUTRAL

    return g > NEUTRAL, NEUTRAL / 2 < abs(g) < 2 * NEUTRAL


def balanced_judge(M, K0, K1, C, got, ref):
    """bench/ritz_onset_hostile.judge on a bare system (M, K0, K1, C) and two onset lists."""
    from bench import ritz_onset_hostile

    return ritz_onset_hostile.judge(SimpleNamespace(M=M, K0=K0, K1=K1, C=C), got, ref)


def first_judge(M, K0, K1, C, got, ref) -> tuple[str, str]:
    """The *first* onset of two solvers (``got``: the one checked, ``ref``: the dense scan;
    objects with p, frequency_hz, or None): "agree" (μ_c within 1e-6, 0.1 Hz), "settled" (they
    differ and the balanced eigenvalues of the tracking solver's _Problem side with ``got``: its
    onset does not grow at p(1 − 1e-7) and grows at p(1 + 1e-7) — bench/ritz_onset_hostile's
    rule — and nothing grows at the earlier dense onset) or "DISAGREE", with the reason."""
    from bench.ritz_onset_hostile import _branch, _is_onset, _pair_growth
    from brakegen.stability.band import NEUTRAL
    from brakegen.stability.onset import _Problem

    if got is None and ref is None:
        return "agree", ""
    if got is not None and ref is not None and abs(got.p - ref.p) <= 1e-6 * max(1.0, ref.p) \
            and abs(got.frequency_hz - ref.frequency_hz) < 0.1:
        return "agree", ""
    prob = _Problem(M, K0, K1, C)
    damped = C is not None

    def meets(p, hz):
        """A pair meets at p (Re (s1 − s2)² of the two upper-half eigenvalues nearest hz changes
        sign from − to + across p(1 ∓ 1e-6)) and grows beyond the band by p(1 + 1e-3): the
        coalescence is the onset by the solvers' stated rule (stability.onset._WEAK)."""
        def d(q):
            s = prob.s_of(prob.vals(q))
            up = s[s.imag >= 0]
            k = np.argsort(np.abs(up.imag / (2 * np.pi) - hz))[:2]
            return float(((up[k[0]] - up[k[1]]) ** 2).real)
        return d(p * (1 - 1e-6)) < 0 < d(p * (1 + 1e-6)) and _pair_growth(prob, p * (1 + 1e-3), hz) > NEUTRAL

    def valid(o):
        below, above = _is_onset(prob, o.p, o.frequency_hz, damped)
        if below:
            return False, "growing below"
        if above or meets(o.p, o.frequency_hz):
            return True, ""
        return False, "not growing above, no pair meeting there"

    if got is not None:
        ok, why = valid(got)
        if not ok:
            return "DISAGREE", f"onset {got.p!r} at {got.frequency_hz:.2f} Hz: {why}"
    edge = got is not None and damped and _branch(prob, got.p * (1 - 1e-7), got.frequency_hz)[0] > 0
    if edge:
        # the band's edge of a branch with σ > 0 below it. By the solvers' rules its onset is
        # the pair's meeting when it meets there, else σ = 0 of the branch when that lies within
        # 1e-3·p before the edge (stability.onset._brentq_back's window, which the batched study
        # shares), else the edge itself: a crossing that slow grows by < 5e-5·|s| per unit μ
        if meets(got.p, got.frequency_hz):
            why = "a pair meeting where sigma > 0 of round-off size (g << band) before"
        elif _branch(prob, got.p * (1 - 1e-3), got.frequency_hz)[0] <= 0:
            return "DISAGREE", f"onset {got.p!r} at the band's edge, but sigma = 0 lies within 1e-3 p before it"
        else:
            why = "slow crossing: sigma = 0 more than 1e-3 p before the band's edge (the solvers' window)"
    if ref is not None and (got is None or ref.p < got.p):
        ok, _ = valid(ref)
        q = ref.p * (1 + 1e-6) + 1e-12
        if got is not None and q >= got.p:
            # the dense onset lies within 1e-6·p before the checked one: valid()'s windows
            # (p(1 ∓ 1e-6)) and a probe at p(1 + 1e-6) would reach past the checked onset and
            # see its growth (seed 24: a pair meeting at 0.61098466, g ~ 1e-11 before it, the dense
            # onset 4.7e-7·p earlier on the lower of its two frequencies, 1.6 Hz apart there —
            # mpmath at 50 digits). Judge the dense onset by the growth half-way between the two.
            ok, q = False, 0.5 * (ref.p + got.p)
        g = _branch(prob, q, ref.frequency_hz)[1]
        # the same branch growing (σ > 0) all the way from the dense onset to the band's edge:
        # that slow crossing's σ = 0, beyond the solvers' window (the dense scan's bisection on
        # σ reaches a whole grid cell back, 1e-3 absolute)
        same = edge and abs(ref.frequency_hz - got.frequency_hz) < 1e-3 * got.frequency_hz and all(
            _branch(prob, q, got.frequency_hz)[0] > 0 for q in np.linspace(ref.p * (1 + 1e-6), got.p, 6))
        if (ok or g > NEUTRAL) and not (same and ref.p < got.p * (1 - 1e-3)):
            return "DISAGREE", (f"the dense onset {ref.p!r} at {ref.frequency_hz:.2f} Hz is earlier and valid "
                                f"(balanced g at p(1 + 1e-6) {g:.3g})")
    if edge:
        return "settled", why
    return "settled", "dense onset later or not confirmed"


def run_cli(*args) -> tuple[int, str, str]:
    from brakegen.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


def write(b, folder: Path, name: str) -> Path:
    p = folder / name
    p.write_text(b.to_toml(), encoding="utf-8")
    return p


# ---------------------------------------------------------------------------------------------
# 4. paper onsets (stability vs dense vs balanced eigenvalues)


def drawn_brakes(draw, rng, n: int):
    """(k, brake) for k = 1 … n: the first n brakes that ``draw(rng)`` gives (None: a refused
    draw, drawn again)."""
    k = 0
    while k < n:
        b = draw(rng)
        if b is not None:
            k += 1
            yield k, b


def check_paper_onsets(rng, n: int) -> Check:
    from brakegen import analysis
    from brakegen.assembly import assemble
    from brakegen.stability import solvers

    c = Check("paper onsets (stability vs dense scan, balanced third judgement)")
    zero = Check("paper mu_c = 0 (only where growing at once)")
    stable = 0
    for _, b in drawn_brakes(draw_paper, rng, n):
        sign = b.model.friction_direction
        for model, o in zip(assemble(b), analysis.critical_friction(b, mu_max=MU_MAX)):
            K1 = sign * model.friction_stiffness
            ref = solvers.get("dense").first(model.M, model.lining_stiffness, K1, model.C, p_max=MU_MAX)
            got = None if o.mu_critical is None else SimpleNamespace(p=o.mu_critical, frequency_hz=o.frequency_hz)
            v, why = first_judge(model.M, model.lining_stiffness, K1, model.C, got, ref)
            c.add(v != "DISAGREE", f"S={model.S} [{describe(b)}]: stability {o.mu_critical} @ {o.frequency_hz}, "
                  f"dense {None if ref is None else (ref.p, ref.frequency_hz)}: {why}", settled=v == "settled", why=why)
            stable += o.mu_critical is None and ref is None
            if o.mu_critical == 0.0:
                # growing at once: the reference grows at a small μ
                g = ref_growth(model.M, model.lining_stiffness + 1e-6 * K1, model.C)[0]
                zero.add(verdict(g)[0], f"S={model.S} [{describe(b)}]: mu_c = 0 but g(1e-6) = {g:.3g}")
    c.name += f" [{stable} orders stable to mu_max = {MU_MAX:g} by both]"
    return c, zero


# ---------------------------------------------------------------------------------------------
# 1. sweeps


def _friction_list(b, onsets_signed, rng) -> list[float]:
    """Friction values (as configured) crossing zero, and at μ_c(1 ∓ 1e-3) of each onset."""
    sgn = b.model.rotation_sign
    vals = list(np.round(rng.uniform(-1.2, 1.2, 5), 6)) + [0.0]
    for mu in onsets_signed:  # signed μ of the equations of motion
        vals += [sgn * mu * (1 - 1e-3), sgn * mu * (1 + 1e-3)]
    return sorted(set(float(v) for v in vals))


def _sweep_rows(path, axes) -> dict:
    vary = []
    for key, values in axes:
        vary += ["--vary", f"{key}=" + ",".join(repr(float(v)) for v in values)]
    status, out, err = run_cli("sweep", "--params", path, *vary, "--format", "json", "--quiet")
    if status != 0:
        raise RuntimeError(f"sweep exit {status}: {err.strip()}")
    return json.loads(out)


def _sweep_axes(b, rng, friction: list, slow: tuple, p_slow: float) -> list:
    """A sweep's axes: the slow axis ``slow`` (key, values) first with probability ``p_slow``
    (streamed), then ``friction`` and the lining modulus over a factor e^±2."""
    E = b.value("lining.E")
    axes = [slow] if rng.uniform() < p_slow else []
    return axes + [("friction", friction), ("lining.E", [E, E * float(np.exp(rng.uniform(-2, 2)))])]


def _judge_point(s_sw, f_sw, ref, damped: bool) -> tuple[bool, bool, bool, bool]:
    """(agrees, the sweep's verdict, the reference's, at a verdict's edge) of one sweep point —
    its growth rate ``s_sw`` (1/s) at ``f_sw`` (Hz) — against the reference (g, σ, f, second σ)
    of :func:`ref_growth`: the same verdict, and where σ is defined (growing, or damped) the same
    σ, and the same frequency when the fastest mode is clear of the second."""
    from brakegen.stability.band import FLOOR, NEUTRAL

    g, sig, hz, second = ref
    grow, edge = verdict(g)
    w = 2 * math.pi * (f_sw if f_sw is not None else 0.0)
    # the sweep's σ read by the band's own rule, normalised by max(|s|, FLOOR·max|s|) as the
    # reference's g is (by its own |s| alone, a 2836 Hz mode at σ = 1.05e-3 1/s — both agree to
    # 1e-10 — was "growing" beside a stiff shoe's 860 kHz mode that makes the reference g 1.9e-8:
    # seed 3, one rule against another, not a wrong σ)
    sw_grow = s_sw is not None and s_sw > NEUTRAL * max(math.hypot(s_sw, w), FLOOR * ref_growth.top)
    scale = math.hypot(sig, 2 * math.pi * hz) if math.isfinite(hz) else 1.0
    ok = sw_grow == grow
    if ok and (grow or damped) and s_sw is not None:
        ok = abs(s_sw - sig) <= 1e-7 * scale + 1e-10 * ref_growth.top
        if ok and sig - second > 1e-6 * scale + 1e-9 * ref_growth.top and f_sw is not None:
            ok = abs(f_sw - hz) <= 1e-6 * max(hz, 1.0)
    return ok, sw_grow, grow, edge


def _point_desc(head: str, pt: dict, axes: list, b, s_sw, f_sw, ref) -> str:
    g, sig, hz, _ = ref
    return (f"{head}friction={pt['friction']!r} {', '.join(f'{k}={pt[k]:.4g}' for k, _ in axes if k != 'friction')} "
            f"[{describe(b)}]: sweep sigma {s_sw!r} at {f_sw} Hz, pencil sigma {sig!r} (g {g:.3g}) at {hz:.6g} Hz")


def check_sweep_paper(rng, n: int, folder: Path) -> tuple[Check, Check]:
    from brakegen import analysis
    from brakegen.assembly import assemble

    pts = Check("paper sweep points (vs state-space pencil eigenvalues)")
    stab = Check("paper sweep verdicts (vs brakegen stability's onsets)")
    for drawn, b in drawn_brakes(draw_paper, rng, n):
        ons = analysis.critical_friction(b, mu_max=1.2)
        sign = b.model.friction_direction
        fr = _friction_list(b, [sign * o.mu_critical for o in ons if o.mu_critical], rng)
        axes = _sweep_axes(b, rng, fr, ("leading.E", [b.value("leading.E"), b.value("leading.E") * 1.7]), 0.5)
        path = write(b, folder, f"sweep_paper_{drawn}.toml")
        data = _sweep_rows(path, axes)
        orders = data["drum_orders"]
        cols = data["columns"]
        for row in data["rows"]:
            pt = dict(zip(cols, row))
            bp = b
            for key, _ in axes:
                bp = bp.with_value(key, pt[key])
            mu = bp.model.signed_friction
            own = all(pt[k] == b.value(k) for k, _ in axes if k != "friction")
            for model, S in zip(assemble(bp), orders):
                ref = ref_growth(model.M, model.stiffness(mu), model.C)
                s_sw, f_sw = pt[f"growth_rate_S{S}"], pt[f"frequency_hz_S{S}"]
                ok, sw_grow, grow, edge = _judge_point(s_sw, f_sw, ref, model.C is not None)
                desc = _point_desc(f"S={S} ", pt, axes, b, s_sw, f_sw, ref)
                pts.add(ok, desc, edge=edge)
                if own:  # against stability's first onset of this order (same direction)
                    o = next(o for o in ons if o.S == S)
                    along = mu * sign
                    if o.mu_critical is None:
                        if along >= 0 and along <= 1.2:
                            stab.add(not sw_grow, f"stable to 1.2 by stability; {desc}", edge=edge)
                    elif 0 <= along < o.mu_critical:
                        stab.add(not sw_grow, f"below mu_c {o.mu_critical!r} by stability; {desc}", edge=edge)
                    elif abs(along / o.mu_critical - (1 + 1e-3)) < 1e-9:
                        stab.add(sw_grow or not grow, f"just past mu_c {o.mu_critical!r}; {desc}", edge=edge)
    return pts, stab


def ritz_ref(sys_, mu: float, f_max: float):
    M, K0, K1, C = condensed(sys_.M, sys_.K0, sys_.K1, sys_.C)
    return ref_growth(M, K0 + mu * K1, C, f_max)


def _entered_from_above(sys_, mu: float, hz: float, f_max: float, steps: int = 2000) -> float | None:
    """The frequency (Hz) where the branch growing at friction ``mu`` (signed, as in the
    equations) and ``hz`` started to grow, when that lies above ``f_max``; else None. The branch
    is traced back towards μ = 0 in ``steps`` equal steps on :func:`pencil_eigs` (the nearest
    upper-half eigenvalue to its previous place) until it no longer grows."""
    from brakegen.stability.band import NEUTRAL, normalised_growth

    M, K0, K1, C = condensed(sys_.M, sys_.K0, sys_.K1, sys_.C)
    s_prev = None
    for m in np.linspace(mu, 0.0, steps + 1):
        s = pencil_eigs(M, K0 + m * K1, C)
        g = normalised_growth(s)
        up = np.flatnonzero(s.imag >= 0)
        target = 2j * math.pi * hz if s_prev is None else s_prev
        if s_prev is None:  # the growing one nearest the sweep's frequency
            up = up[g[up] > NEUTRAL]
            if not len(up):
                return None
        k = up[int(np.argmin(np.abs(s[up] - target)))]
        if g[k] <= NEUTRAL:
            f = abs(s[k].imag) / (2 * math.pi)
            return f if f >= f_max else None
        s_prev = s[k]
    return None


def check_unlisted_ritz(rng, n: int) -> Check:
    """`stability`'s count of modes growing at the operating μ without a listed onset
    (ritz_analysis.unlisted_growing, the "note" and JSON growing_unlisted) against the pencil:
    E = the modes growing at μ in the band (pencil_eigs, the band of stability.band) whose branch,
    traced back towards μ = 0 (:func:`_entered_from_above`), started to grow above f_max. The
    count is the growing modes less the listed onsets up to |μ| — E less those that restabilised —
    so it must be that difference on the pencil's count and ≤ E: 0 when E is 0 (no false note)."""
    from brakegen import ritz_analysis as ra
    from brakegen.stability.band import NEUTRAL, normalised_growth

    c = Check("ritz modes growing without a listed onset (vs the pencil, traced back)")
    for drawn, b in drawn_brakes(draw_ritz, rng, n):
        fm, sign = b.model.ritz.f_max, b.model.friction_direction
        ons = ra.onsets(b, 1.2)
        sys_ = ra.system(b)
        M, K0, K1, C = condensed(sys_.M, sys_.K0, sys_.K1, sys_.C)
        for fr in _friction_list(b, [sign * o.mu_c for o in ons if o.mu_c > 0], rng):
            bp = b.with_value("friction", fr)
            mu = bp.model.signed_friction
            if not 0 <= mu * sign <= 1.2:
                continue
            got = ra.unlisted_growing(ons, ra.operating_modes(bp, sys_), mu)
            s = pencil_eigs(M, K0 + mu * K1, C)
            g = normalised_growth(s)
            grow = s[(g > NEUTRAL) & (s.imag >= 0) & (s.imag < 2 * math.pi * fm)]  # (a divergence: one real root)
            gb = np.abs(g[(s.imag >= 0) & (s.imag < 2 * math.pi * fm)])
            if np.any((gb > NEUTRAL / 2) & (gb < 2 * NEUTRAL)):  # as verdict(): not judged there
                c.add(True, f"[{describe(b)}] mu {mu!r}: a mode at the band's edge", edge=True)
                continue
            entered = sum(_entered_from_above(sys_, mu, abs(x.imag) / (2 * math.pi), fm) is not None for x in grow)
            listed = sum(1 for o in ons if o.mu_c <= abs(mu))
            ok = got == max(0, len(grow) - listed) and got <= entered
            c.add(ok, f"[{describe(b)}] mu {mu!r}: stability says {got} growing without a listed onset; pencil: "
                  f"{len(grow)} growing, {entered} of them since above f_max {fm:g} Hz, {listed} onsets listed to |mu|",
                  settled=got > 0, why="growing since above f_max (traced back), as stability says")
    return c


def check_sweep_ritz(rng, n: int, folder: Path) -> tuple[Check, Check]:
    from brakegen import ritz_analysis as ra

    pts = Check("ritz sweep points (vs state-space pencil eigenvalues in the band)")
    stab = Check("ritz sweep verdicts (vs brakegen stability's onsets)")
    for drawn, b in drawn_brakes(draw_ritz, rng, n):
        fm = b.model.ritz.f_max
        sign = b.model.friction_direction
        ons = ra.onsets(b, 1.2)
        fr = _friction_list(b, [sign * o.mu_c for o in ons if o.mu_c > 0], rng)
        key = "trailing.supports.end.radial"
        axes = _sweep_axes(b, rng, fr, (key, [b.value(key), 3e7]), 0.4)
        path = write(b, folder, f"sweep_ritz_{drawn}.toml")
        data = _sweep_rows(path, axes)
        cols = data["columns"]
        systems = {}
        for row in data["rows"]:
            pt = dict(zip(cols, row))
            slow = tuple(pt[k] for k, _ in axes if k not in ("friction", "lining.E"))
            keyE = (slow, pt["lining.E"])
            if keyE not in systems:
                bp = b
                for key, _ in axes:
                    if key != "friction":
                        bp = bp.with_value(key, pt[key])
                systems[keyE] = ra.system(bp)
            sys_ = systems[keyE]
            mu = b.model.rotation_sign * pt["friction"]
            ref = ritz_ref(sys_, mu, fm)
            s_sw, f_sw = pt["growth_rate"], pt["frequency_hz"]
            ok, sw_grow, grow, edge = _judge_point(s_sw, f_sw, ref, sys_.C is not None)
            desc = _point_desc("", pt, axes, b, s_sw, f_sw, ref)
            pts.add(ok, desc, edge=edge)
            own = all(pt[k] == b.value(k) for k, _ in axes if k != "friction")
            if own:
                along = mu * sign
                first = ons[0].mu_c if ons else math.inf
                if 0 <= along < min(first, 1.2):
                    # (the onsets listed are those of branches starting to grow inside the band:
                    # a branch growing since above f_max that drifted into it has none — seed 13,
                    # a 3071 Hz pair meeting at μ 0.274 and growing at 2968 Hz by μ 0.5, f_max 3000)
                    hz = _entered_from_above(sys_, mu, f_sw, fm) if sw_grow and not edge else None
                    stab.add(not sw_grow or hz is not None, f"below the first onset {first!r} by stability; {desc}",
                             edge=edge, settled=hz is not None, why="a branch growing since above the band (f_max)")
                for o in ons:
                    if o.mu_c > 0 and abs(along / o.mu_c - (1 + 1e-3)) < 1e-9:
                        stab.add(sw_grow or not grow, f"just past the onset {o.mu_c!r} at {o.frequency_hz:.1f} Hz; "
                                 f"{desc}", edge=edge)
    return pts, stab


# ---------------------------------------------------------------------------------------------
# 2. Monte-Carlo per design


def _same_mu(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 1e-6 * max(abs(b), 1e-3)


def check_mc_paper(rng, n: int) -> Check:
    from brakegen import analysis
    from brakegen.assembly import assemble
    from brakegen.studies import paper_batch

    c = Check("paper Monte-Carlo designs (batch vs brakegen stability of the design's file)")
    keys = ["friction", "lining.E", "model.damping.drum", "model.damping.leading", "leading.arc"]
    for drawn, b in drawn_brakes(draw_paper, rng, n):
        rows = []
        base = [b.model.friction, b.value("lining.E"), b.model.damping.drum, b.model.damping.leading,
                b.value("leading.arc")]
        for _ in range(6):  # scattered: friction across zero, lining over two decades, damping to 0.3
            rows.append([float(rng.uniform(-1.0, 1.0)), base[1] * float(np.exp(rng.uniform(-2.3, 2.3))),
                         float(rng.choice([0.0, rng.uniform(0, 0.3)])), float(rng.choice([0.0, rng.uniform(0, 0.3)])),
                         base[4] * float(rng.uniform(0.9, 1.0))])
        rows.append([0.0] + base[1:])  # zero friction
        rows.append([-0.0] + base[1:])
        X = np.array(rows)
        designs = [_design(b, keys, r) for r in X]
        singles = [analysis.critical_friction(d, mu_max=MU_MAX) for d in designs]
        # designs at μ_c(1 ∓ 1e-6) of an onset, in its own direction
        extra = []
        for d, r, ons in zip(designs, X, singles):
            for o in ons:
                if o.mu_critical:
                    sgn = d.model.friction_direction * d.model.rotation_sign
                    for f in (1 - 1e-6, 1 + 1e-6):
                        extra.append([sgn * o.mu_critical * f, *r[1:]])
                    break
        if extra:
            X = np.vstack([X, extra])
            designs += [_design(b, keys, r) for r in extra]
            singles += [analysis.critical_friction(d, mu_max=MU_MAX) for d in designs[len(singles):]]
        out = paper_batch.evaluate(b, keys, X, MU_MAX)
        for i, (d, ons) in enumerate(zip(designs, singles)):
            _compare_paper(c, d, ons, out, i, MU_MAX)
        # an onset just inside / just outside --mu-max: the same design at mu_max = μ_c(1 ± 1e-6)
        for d, r, ons in zip(designs[:8], X[:8], singles[:8]):
            o = next((o for o in ons if o.mu_critical), None)
            if o is None:
                continue
            m = next(m for m in assemble(d) if m.S == o.S)
            for f in (1 - 1e-6, 1 + 1e-6):
                mm = o.mu_critical * f
                one = paper_batch.evaluate(b, keys, r[None], mm)
                # (an undamped pair met at μ_c that clears the band only past mm — a weak
                # coupling, g rising as √(p − μ_c) — is at the verdict's edge at mm: seed 17's
                # S = 3 on a 3e5 Pa lining, g = 4.15e-8 at μ_c(1 + 1e-6) by mpmath at 40 digits,
                # the band crossed at μ_c(1 + 1.45e-6); `stability --mu-max` lists the onset from
                # between 1 + 1.3e-6 and 1 + 1.5e-6, the batch from between 1 + 5e-7 and 1 + 1e-6,
                # where its double-precision σ of the coalescence (~√ε·|s|) reads above the band)
                g_mm = ref_growth(m.M, m.stiffness(d.model.friction_direction * mm), m.C)[0]
                _compare_paper(c, d, analysis.critical_friction(d, mu_max=mm), one, 0, mm,
                               edge_S=o.S if verdict(g_mm)[1] else None)
    return c


def _design(b, keys, row):
    for k, v in zip(keys, row):
        b = b.with_value(k, float(v))
    return b


def _compare_paper(c: Check, d, ons, out, i, mu_max, edge_S: int | None = None):
    """Batch row ``i`` of ``out`` against the single path's onsets ``ons`` and operating point;
    ``edge_S``: the order whose onset is at the verdict's edge at mu_max (a mismatch there is not
    judged; check_mc_paper)."""
    for j, o in enumerate(ons):
        got = float(out["onset_mu"][i, j])
        want = math.nan if o.mu_critical is None else o.mu_critical
        ok = _same_mu(got, want)
        if ok and o.mu_critical is not None:
            ok = abs(float(out["onset_hz"][i, j]) - o.frequency_hz) <= 1e-4 * max(o.frequency_hz, 1.0)
        c.add(ok, f"S={o.S} mu_max={mu_max!r} [{describe(d)}]: batch {got!r} @ {out['onset_hz'][i, j]!r} Hz, "
              f"stability {o.mu_critical!r} @ {o.frequency_hz!r} Hz", edge=o.S == edge_S and not ok)
    from brakegen.assembly import assemble

    top = max(ons, key=lambda o: o.growth_rate)
    g = float(out["growth_rate"][i])
    scale = max(abs(top.growth_rate), 1e-9)
    # (σ of a pair near its coalescence carries ~√ε·|s| in double precision: 1e-8·|s| allowed)
    w = 2 * math.pi * (top.growth_frequency_hz or 0.0)
    ok = bool(out["unstable"][i]) == any(o.unstable for o in ons) and \
        abs(g - top.growth_rate) <= 1e-7 * scale + 1e-8 * w + 1e-6
    # at the band's edge (the reference's g within 2× of NEUTRAL) the verdict is not judged
    mu = d.model.signed_friction
    edge = any(verdict(ref_growth(m.M, m.stiffness(mu), m.C)[0])[1] for m in assemble(d))
    c.add(ok, f"operating point [{describe(d)}]: batch sigma {g!r} unstable {bool(out['unstable'][i])}, "
          f"stability sigma {top.growth_rate!r} unstable {[o.unstable for o in ons]}", edge=edge and not ok)


def check_mc_ritz(rng, n: int) -> Check:
    from brakegen import ritz_analysis as ra
    from brakegen.studies import ritz_batch

    c = Check("ritz Monte-Carlo designs (batch vs brakegen stability of the design's file)")
    keys = ["friction", "lining.E", "model.damping.drum", "model.damping.trailing"]
    mu_max = 1.0
    for _, b in drawn_brakes(draw_ritz, rng, n):
        base = [b.model.friction, b.value("lining.E"), b.model.damping.drum, b.model.damping.trailing]
        rows = [[float(rng.uniform(-1.0, 1.0)), base[1] * float(np.exp(rng.uniform(-1.5, 1.5))),
                 float(rng.choice([0.0, rng.uniform(0, 0.3)])), float(rng.choice([0.0, rng.uniform(0, 0.3)]))]
                for _ in range(2)] + [[0.0] + base[1:]]
        designs = [_design(b, keys, r) for r in rows]
        singles = [ra.onsets(d, mu_max) for d in designs]
        for d, r, ons in zip(list(designs), list(rows), list(singles)):
            o = next((o for o in ons if o.mu_c > 0), None)
            if o is not None:
                sgn = d.model.friction_direction * d.model.rotation_sign
                for f in (1 - 1e-6, 1 + 1e-6):
                    rows.append([sgn * o.mu_c * f, *r[1:]])
                    designs.append(_design(b, keys, rows[-1]))
                    singles.append(ons)  # the friction changes no onset
                break
        X = np.array(rows)
        out = ritz_batch.evaluate(b, keys, X, mu_max)
        for i, (d, ons) in enumerate(zip(designs, singles)):
            got = [(float(m), float(f)) for m, f in zip(out["onset_mu"][i], out["onset_hz"][i]) if not math.isnan(m)]
            ok = len(got) == len(ons) and all(_same_mu(m, o.mu_c) and abs(f - o.frequency_hz) <= 1e-4 * max(f, 10.0)
                                              for (m, f), o in zip(got, ons))
            c.add(ok, f"onsets [{describe(d)}]: batch {[(round(m, 7), round(f, 1)) for m, f in got]}, "
                  f"stability {[(round(o.mu_c, 7), round(o.frequency_hz, 1)) for o in ons]}")
            # the verdict `stability` prints ("grows": the band over every mode, as the scan
            # judges), σ of the fastest-growing such mode, else of the least-decaying one
            modes = ra.operating_modes(d)
            pool = [m for m in modes if m.unstable] or modes
            top = max(pool, key=lambda m: m.growth_rate) if pool else None
            want_g = top.growth_rate if top else 0.0
            want_u = any(m.unstable for m in modes)
            g = float(out["growth_rate"][i])
            ok = bool(out["unstable"][i]) == want_u and abs(g - want_g) <= 1e-7 * max(abs(want_g), 1.0)
            c.add(ok, f"operating point [{describe(d)}]: batch sigma {g!r} unstable {bool(out['unstable'][i])}, "
                  f"stability sigma {want_g!r} unstable {want_u}")
    return c


def check_mc_cli(rng, folder: Path) -> Check:
    """One whole `brakegen montecarlo` (paper basis, --mu crossing zero, damping to 0.3) against
    `brakegen stability` of each design's file."""
    import csv

    from brakegen import analysis, params

    c = Check("montecarlo CLI rows (paper, --mu across 0, damping scattered; vs stability per design)")
    b = None
    while b is None:
        b = draw_paper(rng)
    path = write(b, folder, "mc_paper.toml")
    out = folder / "mc.csv"
    status, _, err = run_cli("montecarlo", "--params", path, "--mu", "normal:0:0.5",
                             "--scatter", "model.damping.drum=uniform:0:0.3", "--scatter",
                             f"lining.E=lognormal:{b.value('lining.E')!r}:80%", "--samples", "48", "--seed", "3",
                             "--scheduler", "synchronous", "--out", out, "--quiet")
    if status != 0:
        c.add(False, f"montecarlo exit {status}: {err.strip()} [{describe(b)}]")
        return c
    for row in csv.DictReader(out.open()):
        d = b.with_value("friction", float(row["friction"])).with_value(
            "model.damping.drum", float(row["model.damping.drum"])).with_value("lining.E", float(row["lining.E"]))
        ons = analysis.critical_friction(d, mu_max=MU_MAX)
        first = min((o.mu_critical for o in ons if o.mu_critical is not None), default=math.nan)
        got = float(row["mu_c"]) if row["mu_c"] != "" else math.nan
        unstable = any(o.unstable for o in ons)
        ok = _same_mu(got, first) and (row["unstable"] == "1") == unstable
        c.add(ok, f"friction {row['friction']} zeta_d {row['model.damping.drum']} E {row['lining.E']} "
              f"[{describe(b)}]: csv mu_c {row['mu_c']!r} unstable {row['unstable']}, stability {first!r} {unstable}")
    del params
    return c


# ---------------------------------------------------------------------------------------------
# 3. sensitivities


def _fd(onset_of, b, key: str, h: float):
    """Central differences (μ_c, f) of ``onset_of(brake)`` with steps h and h/2, Richardson."""
    p = float(b.value(key))
    out = []
    if ".supports." in key and p == 0.0:  # a free end: no spring below 0, forward differences
        o = onset_of(b)
        for step in (h, h / 2):
            a = onset_of(b.with_value(key, p + step))
            if a is None or o is None:
                return None
            out.append(((a[0] - o[0]) / step, (a[1] - o[1]) / step))
        (m1, f1), (m2, f2) = out
        return (2 * m2 - m1, 2 * f2 - f1), (abs(m2 - m1), abs(f2 - f1))
    for step in (h, h / 2):
        a, z = onset_of(b.with_value(key, p + step)), onset_of(b.with_value(key, p - step))
        if a is None or z is None:
            return None
        out.append(((a[0] - z[0]) / (2 * step), (a[1] - z[1]) / (2 * step)))
    (m1, f1), (m2, f2) = out
    return (m2 + (m2 - m1) / 3, f2 + (f2 - f1) / 3), (abs(m2 - m1), abs(f2 - f1))


def _step(b, key: str) -> float:
    p = float(b.value(key))
    if key.endswith((".start", ".arc")):
        return 1e-3
    return 1e-4 * abs(p) if p else 1e-3


def check_sensitivity(rng, n_paper: int, n_ritz: int) -> Check:
    from brakegen import analysis, ritz_analysis as ra
    from brakegen.sensitivity import onsets as sens

    c = Check("sensitivity dmu_c/dp, df/dp (vs central differences of the onsets)")
    keys_paper = ["lining.E", "leading.arc", "trailing.start", "drum.wall", "shoe.inertia", "lining.thickness"]
    drawn = 0
    while drawn < n_paper:
        b = draw_paper(rng)
        if b is None:
            continue
        keys = [k for k in keys_paper if _applies(b, k)]
        res = sens.onset_sensitivities(b, keys, mu_max=MU_MAX)
        res = [r for r in res if not r.note]
        if not res:
            continue
        drawn += 1
        for r in res:
            S = int(r.label.split("=")[1])

            def onset_of(bb, S=S):
                o = next(o for o in analysis.critical_friction(bb, mu_max=MU_MAX) if o.S == S)
                return None if o.mu_critical is None else (o.mu_critical, o.frequency_hz)

            for s in r.sensitivities:
                _judge_sens(c, b, s, r, onset_of)
    drawn = 0
    while drawn < n_ritz:
        b = draw_ritz(rng)
        if b is None:
            continue
        keys = ["lining.E", "leading.arc", "trailing.E", "leading.supports.start.tangential"]
        ons = ra.onsets(b, 1.0)
        if ons and rng.uniform() < 0.5:  # an onset 0.2 % below the band's edge f_max
            import re

            from brakegen import params

            f_edge = ons[int(rng.integers(0, len(ons)))].frequency_hz * 1.002
            # (a divergence, 0 Hz, has no band edge to sit below: f_max = 0 is refused — seed
            # 8 stopped on that InputError; the draw is kept, so earlier seeds draw as before)
            if f_edge > 0:
                b = params.loads(re.sub(r"f_max = [0-9.e+]+", f"f_max = {f_edge!r}", b.to_toml()), "<band edge>")
        res = [r for r in sens.onset_sensitivities(b, keys, mu_max=1.0) if not r.note]
        if not res:
            continue
        drawn += 1
        for r in res[:3]:
            def onset_of(bb, r=r):
                cand = ra.onsets(bb, 1.0)
                if not cand:
                    return None
                # (a divergence's frequency is 0 Hz: frequencies compared to at least 1 Hz)
                f_r = max(r.frequency_hz, 1.0)
                o = min(cand, key=lambda o: abs(o.mu_c - r.mu_c) / r.mu_c + abs(o.frequency_hz - r.frequency_hz) / f_r)
                if abs(o.mu_c - r.mu_c) > 0.05 * r.mu_c or abs(o.frequency_hz - r.frequency_hz) > 0.05 * f_r:
                    return None
                return o.mu_c, o.frequency_hz

            for s in r.sensitivities:
                _judge_sens(c, b, s, r, onset_of)
    return c


def _applies(b, key: str) -> bool:
    from brakegen.errors import InputError

    try:
        b.value(key)
        return True
    except InputError:
        return False


def _judge_sens(c: Check, b, s, r, onset_of):
    h = _step(b, s.key)
    if s.key.endswith(".tangential") and s.value == 0.0:
        h = 1e4
    fd = _fd(onset_of, b, s.key, h)
    desc = f"{r.label} mu_c {r.mu_c:.6g} @ {r.frequency_hz:.1f} Hz, {s.key} = {s.value:.6g} [{describe(b)}]"
    if fd is None:
        c.add(False, f"{desc}: the onset leaves [0, mu_max] or the band within the step", edge=True)
        return
    (dm, df), (em, ef) = fd
    p = s.value if s.value else 1.0
    # normalised: (p/μ_c)·dμ/dp and (p/f)·df/dp, compared to 1e-4 absolute + 1e-3 relative + the
    # difference's own error estimate
    nm_s, nm_fd, nm_e = p / r.mu_c * s.d_mu_c, p / r.mu_c * dm, abs(p / r.mu_c) * em
    f_r = max(r.frequency_hz, 1.0)  # (a divergence, 0 Hz: df/dp in Hz, not relative)
    nf_s, nf_fd, nf_e = p / f_r * s.d_frequency_hz, p / f_r * df, abs(p / f_r) * ef
    ok = (abs(nm_s - nm_fd) <= 1e-4 + 1e-3 * abs(nm_fd) + 10 * nm_e and
          abs(nf_s - nf_fd) <= 1e-4 + 1e-3 * abs(nf_fd) + 10 * nf_e)
    c.add(ok, f"{desc}: dmu/dp {s.d_mu_c:.6g} vs fd {dm:.6g} (+-{em:.1g}), df/dp {s.d_frequency_hz:.6g} vs fd "
          f"{df:.6g} (+-{ef:.1g})")


# ---------------------------------------------------------------------------------------------
# fit on data it cannot fit


def undamped_hz(b) -> dict:
    """{S: the undamped μ = 0 frequencies (Hz, ascending)} — what `brakegen fit` fits (its help:
    the damping ratios are not applied) —, from eigvalsh(K0, M) here."""
    import scipy.linalg as sl

    from brakegen.assembly import assemble

    return {m.S: list(np.sqrt(np.clip(sl.eigvalsh(0.5 * (m.lining_stiffness + m.lining_stiffness.T), m.M), 0, None))
                      / (2 * math.pi)) for m in assemble(b)}


def check_fit(rng, n: int, folder: Path) -> Check:
    """``brakegen fit`` on measured frequencies no parameter set matches (the model's own ×0.3 … 3,
    at random): its pairs and residuals must be those of ``brakegen modes`` on the fitted file,
    (undamped, as its help says) its values within the bounds and a local minimum of its cost (no ±0.5 % move of one
    parameter within the bounds lowers it), and a parameter held at a bound has no standard
    error (a covariance at an active bound is no uncertainty)."""
    from brakegen import analysis, params

    c = Check("fit on data it cannot fit (vs the fitted file's undamped modes, a local minimum, the bounds)")
    for drawn, b in drawn_brakes(draw_paper, rng, n):
        orders = analysis.natural_modes(b)
        rows = []
        for _ in range(int(rng.integers(2, 5))):
            o = orders[int(rng.integers(0, len(orders)))]
            m = o.modes[int(rng.integers(0, len(o.modes)))]
            rows.append((m.frequency_hz * float(np.exp(rng.uniform(np.log(0.3), np.log(3)))), o.S))
        csv = folder / f"measured_{drawn}.csv"
        csv.write_text("frequency_hz,drum_order\n" + "".join(f"{f!r},{S}\n" for f, S in rows))
        keys = list(rng.choice(["lining.E", "drum.E", "shoe.E", "lining.thickness"], int(rng.integers(1, 3)), replace=False))
        spec = []
        for k in keys:
            v = b.value(k)
            spec.append(f"{k}={v * 0.5!r}:{v * 2!r}" if rng.uniform() < 0.5 else k)
        out = folder / f"fitted_{drawn}.toml"
        status, text, err = run_cli("fit", "--params", write(b, folder, f"fit_{drawn}.toml"), "--measured", csv,
                                    "--free", ",".join(spec), "--json", "--out", out)
        desc = f"measured {[(round(f, 1), S) for f, S in rows]}, --free {','.join(spec)} [{describe(b)}]"
        if status != 0:
            c.add(status == 2 and len(err.strip().splitlines()) == 1, f"exit {status}: {err.strip()[:200]}; {desc}")
            continue
        res = json.loads(text)
        fb = params.load(str(out))
        fo = undamped_hz(fb)
        ok, why = True, []
        for pr, r in zip(res["pairs"], res["residuals_hz"]):
            f = fo[pr["drum_order"]][pr["mode"] - 1]
            if abs(f - pr["model_hz"]) > 1e-9 * f or abs(r - (pr["model_hz"] - pr["frequency_hz"])) > 1e-9 * f:
                ok = False
                why.append(f"pair {pr}: modes of the fitted file give {f!r}")
        bounds = {}
        for k, sp in zip(keys, spec):
            v = b.value(k)
            bounds[k] = (v * 0.5, v * 2) if "=" in sp else (v / 100, v * 100)
        for e in res["fitted"]:
            lo, hi = bounds[e["key"]]
            if not lo * (1 - 1e-12) <= e["value"] <= hi * (1 + 1e-12):
                ok = False
                why.append(f"{e['key']} = {e['value']!r} outside [{lo!r}, {hi!r}]")
            at = min(abs(e["value"] / lo - 1), abs(e["value"] / hi - 1)) < 1e-6
            if at and e["std_error"] is not None:
                ok = False
                why.append(f"{e['key']} = {e['value']!r} at its bound with a standard error {e['std_error']!r}")

        def cost(brake):
            fo = undamped_hz(brake)
            return sum(((fo[pr["drum_order"]][pr["mode"] - 1] - pr["frequency_hz"]) / pr["frequency_hz"]) ** 2
                       for pr in res["pairs"])

        c0 = cost(fb)
        for e in res["fitted"]:
            lo, hi = bounds[e["key"]]
            for f in (0.995, 1.005):
                v = min(max(e["value"] * f, lo), hi)
                if v == e["value"]:
                    continue
                c1 = cost(fb.with_value(e["key"], v))
                if c1 < c0 * (1 - 1e-6) - 1e-12:
                    ok = False
                    why.append(f"{e['key']} x{f}: cost {c1:.6g} below the fit's {c0:.6g}")
        c.add(ok, f"{'; '.join(why)}; {desc}")
    return c


def check_fit_recovery(rng, n: int, folder: Path) -> Check:
    """``brakegen fit`` on exact data it can fit: the 10 lowest undamped μ = 0 frequencies
    (:func:`undamped_hz`, no drum orders given: a user with frequencies alone) of the brake with
    one or two keys (lining.E, drum.E, shoe.E, lining.thickness ×¼ … 4; leading.arc, trailing.arc
    ±8°) at drawn values, fitted from the file's values within those ranges. Recovered: every
    fitted value within 1e-6 of the drawn one — the truth is the drawn value, so a miss is a
    minimum the search did not leave (a mode crossing between drum orders, which do not couple
    in the paper model). A key that moves nothing (shoe.E where both shoes override E) must be
    refused ("moves none")."""
    from brakegen.errors import InputError

    c = Check("fit recovery on exact data (vs the values the data were made from)")
    logs, arcs = ["lining.E", "drum.E", "shoe.E", "lining.thickness"], ["leading.arc", "trailing.arc"]
    for drawn, b in drawn_brakes(draw_paper, rng, n):
        while True:
            keys = list(rng.choice(logs + arcs, int(rng.integers(1, 3)), replace=False))
            if set(keys) == {"lining.E", "lining.thickness"}:  # only E/t enters
                continue
            spec, t = [], b
            for k in keys:
                v = float(b.value(k))
                lo, hi = (v / 4, v * 4) if k in logs else (v - 8.0, v + 8.0)
                spec.append(f"{k}={lo!r}:{hi!r}")
                value = float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) if k in logs else float(rng.uniform(lo, hi))
                try:
                    t = t.with_value(k, value)
                    b.with_value(k, lo), b.with_value(k, hi)
                except InputError:  # an arc range the shoes' placement does not allow
                    break
            else:
                break
        f = np.sort(np.concatenate([np.asarray(x) for x in undamped_hz(t).values()]))
        f = f[f > 0][:10]
        csv = folder / f"exact_{drawn}.csv"
        csv.write_text("frequency_hz\n" + "".join(f"{float(x)!r}\n" for x in f))
        status, text, err = run_cli("fit", "--params", write(b, folder, f"recover_{drawn}.toml"), "--measured", csv,
                                    "--free", ",".join(spec), "--json")
        truth = [float(t.value(k)) for k in keys]
        desc = f"--free {','.join(spec)}, truth {truth} [{describe(b)}]"
        inert = any(all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in
                        zip(undamped_hz(b).values(), undamped_hz(b.with_value(k, v)).values()))
                    for k, v in zip(keys, truth))
        if inert or status != 0:  # a key both shoes override moves nothing: it must be refused
            c.add(inert and status == 2 and "moves none" in err, f"exit {status}: {err.strip()[:200]}; {desc}")
            continue
        res = json.loads(text)
        got = [e["value"] for e in res["fitted"]]
        ok = all(abs(g - v) <= 1e-6 * abs(v) for g, v in zip(got, truth))
        other = not ok and res["rms_relative"] < 1e-9 and _exact_elsewhere(b, keys, got, f)
        c.add(ok or other, f"fitted {got} ± {[e['std_error'] for e in res['fitted']]} (rms {res['rms_relative']:.2e}, "
              f"{len(res['other_minima'])} other minima); {desc}", settled=other,
              why="another exact solution (each measured frequency a distinct mode of the fitted brake within 1e-9: "
                  "near-equal shoe modes of different drum orders, the data do not tell which)")
    return c


def _exact_elsewhere(b, keys, values, f) -> bool:
    """Whether the brake at the fitted ``values`` of ``keys`` has, for every measured frequency
    ``f``, a distinct undamped mode within 1e-9 of it (:func:`undamped_hz`, not the fit's own
    frequencies or pairing): the fit found another exact solution of the data. Seed 24 brake 8:
    the 10th row (45430.067 Hz, the trailing shoe's mode of S = 2) has the same shoe's modes of
    S = 4 and 7 within 0.05 Hz; paired with S = 7's, shoe.E fits 2.3e-6 below the drawn value,
    every row matched to 1e-11 — the data (frequencies, no drum orders) do not tell which."""
    from scipy.optimize import linear_sum_assignment

    t = b
    for k, v in zip(keys, values):
        t = t.with_value(k, float(v))
    model = np.concatenate([np.asarray(x) for x in undamped_hz(t).values()])
    cost = np.abs(np.log(np.asarray(f)[:, None] / np.maximum(model[None, :], 1e-300)))
    rows, cols = linear_sum_assignment(cost)
    return bool(np.all(cost[rows, cols] < 1e-9))


# ---------------------------------------------------------------------------------------------
# 5. convergence and report tables


def check_convergence(rng, n: int, folder: Path) -> Check:
    """``brakegen convergence --json`` on unusual Ritz brakes (two rungs): every entry of its last
    rung against the brake rebuilt from its own file with that basis (drum_max_order and
    shoe_modes edited in the TOML text) — each onset μ_c and Hz against ritz_analysis.onsets of
    it, each mode's Hz against √eigvalsh(K0, M) of its system —, and each printed change
    against |x_k/x_{k−1} − 1| of the printed values."""
    import re
    import scipy.linalg as sl

    from brakegen import params, ritz_analysis as ra

    c = Check("convergence --json entries (vs the rung's brake rebuilt from its file)")
    for drawn, b in drawn_brakes(draw_ritz, rng, n):
        N0, n0 = max(b.model.ritz.drum_orders), max(b.model.ritz.symmetric, 1)
        ladder = [(max(N0 - 1, 2), max(n0 - 1, 1)), (N0 + 1, n0 + 1)]
        path = write(b, folder, f"conv_{drawn}.toml")
        status, text, err = run_cli("convergence", "--params", path, "--drum-orders", ",".join(str(N) for N, _ in ladder),
                                    "--shoe-modes", ",".join(str(k) for _, k in ladder), "--mu-max", "1", "--json")
        desc = f"ladder {ladder} [{describe(b)}]"
        if status != 0:
            c.add(False, f"exit {status}: {err.strip()[:200]}; {desc}")
            continue
        res = json.loads(text)
        N, k = ladder[-1]
        t = re.sub(r"drum_max_order = \d+", f"drum_max_order = {N}", b.to_toml())
        t = re.sub(r"symmetric = \d+, antisymmetric = \d+", f"symmetric = {k}, antisymmetric = {k}", t)
        rb = params.loads(t, "<last rung>")
        direct = ra.onsets(rb, 1.0)
        sys_ = ra.system(rb)
        lam = sl.eigvalsh(0.5 * (sys_.K0 + sys_.K0.T), sys_.M)
        f_all = np.sqrt(np.clip(lam, 0, None)) / (2 * math.pi)
        last = [(o["mu_c"][-1], o["frequency_hz"][-1]) for o in res["onsets"] if o["mu_c"][-1] is not None]
        ok = len(last) == len(direct) and all(
            any(abs(m - d.mu_c) <= 1e-9 * d.mu_c + 1e-12 and abs(f - d.frequency_hz) <= 1e-6 * d.frequency_hz for d in direct)
            for m, f in last)
        c.add(ok, f"onsets of the last rung {[(round(m, 7), round(f, 1)) for m, f in last]}, direct "
              f"{[(round(d.mu_c, 7), round(d.frequency_hz, 1)) for d in direct]}; {desc}")
        for mode in res["modes"]:
            f = mode["frequency_hz"][-1]
            if f is None or f == 0.0:
                continue
            near = float(f_all[np.argmin(np.abs(f_all - f))])
            ch = mode["change"][-1]
            prev = mode["frequency_hz"][-2]
            # (a free shoe's rigid rotation: λ = 0 to round-off, ~1e-15·λ_max — "0 Hz" at any f below
            # √(1e-12·λ_max)/2π in both computations)
            floor = math.sqrt(1e-12 * float(lam.max())) / (2 * math.pi)
            # (and a low mode's λ carries ~ε·λ_max of either solver's round-off: f to ε·(f_top/f)²
            # relative — seed 6's 9.95 Hz rigid shoe mode beside a 302 kHz top: brakegen and
            # eigvalsh 2.8e-9 and 3.5e-9 either side of mpmath at 30 digits)
            f_top = float(f_all.max())
            ok = (abs(near - f) <= 1e-9 * f + np.finfo(float).eps * f_top ** 2 / f or max(near, f) < floor) and (
                ch is None or prev is None or abs(ch - abs(f / prev - 1)) <= 1e-12)
            c.add(ok, f"mode {mode['label']} at {f!r} Hz (change {ch}): nearest eigenvalue {near!r} Hz; {desc}")
    return c


def check_report(rng, n: int, folder: Path) -> Check:
    """``brakegen report`` on unusual paper brakes: the critical-friction table of report.md (μ_c,
    onset Hz, σ at the configured μ, "squeals in S = …") against analysis.critical_friction and
    the complex modes (pencil_eigs) of the same file, to the printed digits."""
    import re

    from brakegen import analysis
    from brakegen.assembly import assemble

    c = Check("report: critical-friction table (vs direct computation, to the printed digits)")
    for drawn, b in drawn_brakes(draw_paper, rng, n):
        path = write(b, folder, f"report_{drawn}.toml")
        out = folder / f"report_{drawn}"
        status, _, err = run_cli("report", "--params", path, "--out", out, "--mu-max", "1.5")
        if status != 0:
            c.add(False, f"exit {status}: {err.strip()[:200]} [{describe(b)}]")
            continue
        md = (out / "report.md").read_text()
        sec = md[md.index("## 3. Critical friction"):]
        rows = {int(m.group(1)): m.groups()[1:] for m in
                re.finditer(r"(?m)^\| (\d+) \| ([^|]+) \| ([^|]+) \| [^|]* \| ([^|]+) \|$", sec.split("\n\n## ")[0])}
        mu = b.model.signed_friction
        for o, model in zip(analysis.critical_friction(b, mu_max=1.5), assemble(b)):
            got = rows.get(o.S)
            s = pencil_eigs(model.M, model.stiffness(mu), model.C)
            sig = float(np.max(s.real))
            if got is None:
                c.add(False, f"S = {o.S} has no row [{describe(b)}]")
                continue
            mu_t, hz_t, sig_t = (x.strip() for x in got)
            ok = (o.mu_critical is None and mu_t.startswith(">")) or (
                o.mu_critical is not None and abs(float(mu_t) - o.mu_critical) <= 5.01e-5 and
                abs(float(hz_t) - o.frequency_hz) <= 0.0501)
            ok = ok and abs(float(sig_t) - sig) <= 5.01e-4 + 1e-8 * float(np.max(np.abs(s)))
            c.add(ok, f"S = {o.S}: table {got}, direct mu_c {o.mu_critical} @ {o.frequency_hz} Hz, sigma {sig!r} "
                      f"[{describe(b)}]")
        m = re.search(r"squeals in S = ([0-9, ]+)\.", sec)
        said = sorted(int(x) for x in m.group(1).split(",")) if m else []
        grows = sorted(model.S for model in assemble(b)
                       if verdict(ref_growth(model.M, model.stiffness(mu), model.C)[0])[0])
        c.add(said == grows, f"report says squeals in {said}, the eigenvalues grow in {grows} [{describe(b)}]")
    return c


# ---------------------------------------------------------------------------------------------
# main


#: The checks in order: (name, function, arguments after rng — n scaled by the size).
CHECKS = (
    ("paper onsets", "check_paper_onsets", (100,)),
    ("paper sweep", "check_sweep_paper", (30, "folder")),
    ("ritz sweep", "check_sweep_ritz", (12, "folder")),
    ("paper montecarlo", "check_mc_paper", (15,)),
    ("montecarlo cli", "check_mc_cli", ("folder",)),
    ("ritz montecarlo", "check_mc_ritz", (6,)),
    ("ritz unlisted growth", "check_unlisted_ritz", (8,)),
    ("sensitivity", "check_sensitivity", (6, 3)),
    ("fit", "check_fit", (15, "folder")),
    ("fit recovery", "check_fit_recovery", (15, "folder")),
    ("convergence", "check_convergence", (3, "folder")),
    ("report", "check_report", (2, "folder")),
)


def main(size: int = 1, seed: int = 1, only: str | None = None) -> int:
    """Every check (or the one named ``only``, e.g. "sweep" matches both sweeps), each on its
    own generator numpy.random.default_rng([seed, index]): a check's draws do not depend on
    which others run."""
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    checks = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for index, (name, fname, args) in enumerate(CHECKS):
            if only is not None and only not in name:
                continue
            rng = np.random.default_rng([seed, index])
            t = time.perf_counter()
            out = globals()[fname](rng, *(folder if a == "folder" else a * size for a in args))
            out = out if isinstance(out, tuple) else (out,)
            for ch in out:
                print(ch.line(), flush=True)
            print(f"  ({name}: {time.perf_counter() - t:.0f} s)", flush=True)
            checks.extend(out)
    bad = sum(len(ch.bad) for ch in checks)
    print(f"hostile answers (size {size}, seed {seed}): {sum(ch.cases for ch in checks)} cases, "
          f"{sum(ch.agree for ch in checks)} agree ({sum(ch.settled for ch in checks)} settled by a third "
          f"computation), {sum(ch.edge for ch in checks)} not judged (at a verdict's edge), {bad} disagree; "
          f"{time.perf_counter() - t0:.0f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(*(int(a) for a in sys.argv[1:3]), *sys.argv[3:4]))
