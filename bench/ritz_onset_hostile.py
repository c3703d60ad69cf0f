"""Onsets on unusual Ritz brakes: the tracking solver against the dense scan, and two exact laws.

bench/ritz_onset_check.py draws brakes near the reference brake. This draws the corners a
hostile user reaches with valid files: the whole brake scaled ×0.2 … ×4 (a toy to a truck
brake), lining moduli 1e6 … 3e10 Pa, arcs 40 … 170° with unequal shoes (each shoe's own E,
inertia, area ×0.3 … 3), supports from free to 1e12 N/m per end and direction, damping ratios up
to 0.3 per component, small bases (drum orders 0…2–7, 0–5 flexural modes per family, rigid shoe
motion or not), both drum kinds and both friction positions. Per brake:

1. every onset below f_max for 0 ≤ μ ≤ 1 of the tracking solver (what ``brakegen stability``
   runs) against the dense scan, judged as in bench/ritz_onset_check.py (a disagreement is
   settled by the balanced eigenvalues at μ(1 ∓ 1e-7));
2. the mirror law (SPEC §10): the brake mirrored in the drum's x axis (each shoe's arc
   [s, s + a] → [−s − a, −s], its supports' start and end swapped) turning the other way
   (rotation reversed) has the same onsets — μ_c to 1e-7 relative, frequency to 1e-6 (below
   10 Hz to 1e-5 Hz: :data:`HZ_FLOOR`);
3. the scale law: every length ×k (areas ×k², inertias ×k⁴, supports ×k, f_max ×1/k) with the
   same materials scales M by k³ and K, L by k (a shoe rotation's rows by k more: its
   coordinate is an angle), so every μ_c is unchanged and every frequency is ×1/k — checked to
   1e-6 relative undamped, 1e-5 damped (block_damping's ω of a component mode whose λ is
   round-off of its block's λ_max, a near-rigid shoe on weak supports, carries √(ε λ_max):
   C to ~1e-8 relative, a slow damped crossing ~2e-6; measured against mpmath);
4. the μ = 0 modes: finite and ≥ 0, one per coordinate (free shoes: their rotations about the
   drum centre near 0 Hz, never negative or NaN).

KIND (optional) moves every drawn brake into a further corner (:func:`variant`, its own draw
numpy.random.default_rng([seed, 1]), so the brakes are those of the seed without it, moved):
"reverse" — the brake itself turning the other way (not mirrored: other matrices, compared on
M, K0, −K1); "twins" — equal shoes 180° apart (the trailing one the leading one's arc to 0, 1e-9
or 1e-6 relative, its E, inertia, area, supports and damping): near-degenerate pairs; "held" —
each shoe on one spring of its four (or none), either rotation: free rigid motion, divergences;
"curved" — near-twin shoes 180° apart (arcs and E apart by 0, 1e-6, 1e-4 or 1e-2 relative) with
damping ratios 10 … 1000 times apart (or one shoe undamped), the drum undamped or damped as one
of them: each near-degenerate pair split in σ by the damping and coupled by friction, so its
branches veer and curve within a scan interval (the damped bracket's window takes each growing
branch's path across an interval as straight: stability.onset._path_gap).

Run alone: ``PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/ritz_onset_hostile.py
[N] [SEED] [KIND]`` (default 30 brakes, seed 11, no KIND; KIND one of :data:`KINDS`).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

MU_MAX = 1.0
VERBOSE = True  # one line per brake (a slow brake shows where it is)
LENGTHS = ("drum.braking_radius", "drum.wall", "drum.length", "shoe.radius", "lining.thickness", "lining.width",
           "lining.contact_radius")


def _text(rng) -> str:
    from brakegen import params

    fam = [int(rng.integers(0, 6)), int(rng.integers(0, 6))]
    rigid = bool(rng.uniform() > 0.1)
    order = int(rng.integers(2, 8))
    return params.reference_text_with(
        drum_max_order=order, shoe_modes={"symmetric": fam[0], "antisymmetric": fam[1], "rigid": rigid},
        friction_at=str(rng.choice(["surface", "neutral"])), drum=str(rng.choice(["extensible", "inextensible"])))


def draw(rng: np.random.Generator):
    """One unusual Ritz brake (a validated :class:`~brakegen.params.Brake`), or None when the
    drawn basis has no coordinate."""
    from brakegen import params
    from brakegen.errors import InputError

    try:
        b = params.loads(_text(rng), "<unusual Ritz brake>")
    except InputError:
        return None
    k = float(np.exp(rng.uniform(np.log(0.2), np.log(4.0))))
    b = scaled(b, k)
    la, ta = rng.uniform(40.0, 170.0, 2)
    ls = rng.uniform(-30.0, 30.0)
    gap = 360.0 - la - ta
    if gap < 0:
        ta = 360.0 - la - 5.0
        gap = 5.0
    # (arcs narrowed first, so that no intermediate placement overlaps)
    values = {"leading.arc": 1.0, "trailing.arc": 1.0, "leading.start": ls,
              "trailing.start": ls + la + rng.uniform(0.0, gap), "leading.arc ": la, "trailing.arc ": ta,
              "lining.E": float(np.exp(rng.uniform(np.log(1e6), np.log(3e10))))}
    for shoe in ("leading", "trailing"):
        for key in ("E", "inertia", "area"):
            if rng.uniform() < 0.4:
                values[f"{shoe}.{key}"] = b.value(f"{shoe}.{key}") * float(np.exp(rng.uniform(np.log(0.3), np.log(3))))
        for end in ("start", "end"):
            for spring in ("radial", "tangential"):
                u = rng.uniform()
                values[f"{shoe}.supports.{end}.{spring}"] = (
                    0.0 if u < 0.4 else float(10 ** rng.uniform(3, 12)) * k)
    style = rng.integers(0, 3)  # undamped, all damped, one component damped
    for i, part in enumerate(("drum", "leading", "trailing")):
        z = float(10 ** rng.uniform(-3, math.log10(0.3)))
        values[f"model.damping.{part}"] = 0.0 if style == 0 or (style == 2 and i != rng.integers(0, 3)) else z
    f_max = b.model.ritz.f_max  # (with_value rebuilds from the file's text: f_max of scaled() again)
    for key, value in values.items():
        b = b.with_value(key.strip(), value)
    return with_f_max(b, f_max)


KINDS = ("reverse", "twins", "held", "curved")


def variant(b, kind: str, rng: np.random.Generator):
    """``b`` moved into the corner ``kind`` (module docstring), f_max kept."""
    f_max = b.model.ritz.f_max
    if kind == "reverse":
        b = b.with_value("model.rotation", "reverse")
    elif kind == "twins":
        a, ls = min(b.value("leading.arc"), 150.0), b.value("leading.start")
        values = {"leading.arc": 1.0, "trailing.arc": 1.0, "leading.start": ls, "trailing.start": ls + 180.0,
                  "leading.arc ": a, "trailing.arc ": a * (1 + float(rng.choice([0.0, 1e-9, 1e-6]))),
                  "model.damping.trailing": b.model.damping.leading}
        for key in ("E", "inertia", "area"):
            values[f"trailing.{key}"] = b.value(f"leading.{key}")
        for key in SUPPORTS:
            values[f"trailing.supports.{key}"] = b.value(f"leading.supports.{key}")
        for key, value in values.items():
            b = b.with_value(key.strip(), value)
    elif kind == "held":
        b = b.with_value("model.rotation", str(rng.choice(["forward", "reverse"])))
        for shoe in ("leading", "trailing"):
            keep = int(rng.integers(0, 5))  # 4: no spring at all
            for i, key in enumerate(SUPPORTS):
                b = b.with_value(f"{shoe}.supports.{key}", float(10 ** rng.uniform(3, 8)) if i == keep else 0.0)
    elif kind == "curved":
        # near-twin shoes (arcs, E apart by 0 … 1e-2 relative) damped very unequally: each
        # near-degenerate pair is split in σ by the damping while friction couples it, so its
        # two branches veer through one another across a scan interval (curved paths in s)
        a, ls = min(b.value("leading.arc"), 150.0), b.value("leading.start")
        detune = float(rng.choice([0.0, 1e-6, 1e-4, 1e-2]))
        z = float(10 ** rng.uniform(-2.5, math.log10(0.3)))
        ratio = float(10 ** rng.uniform(1, 3))
        zl, zt = (z, z / ratio) if rng.uniform() < 0.5 else (z / ratio, z)
        if rng.uniform() < 0.2:  # one shoe undamped
            zl, zt = (zl, 0.0) if zl > zt else (0.0, zt)
        values = {"leading.arc": 1.0, "trailing.arc": 1.0, "leading.start": ls, "trailing.start": ls + 180.0,
                  "leading.arc ": a, "trailing.arc ": a * (1 + detune),
                  "model.damping.leading": zl, "model.damping.trailing": zt,
                  "model.damping.drum": float(rng.choice([0.0, min(zl, zt), max(zl, zt)]))}
        for key in ("E", "inertia", "area"):
            values[f"trailing.{key}"] = b.value(f"leading.{key}") * (1 + (detune if key == "E" else 0.0))
        for key in SUPPORTS:
            values[f"trailing.supports.{key}"] = b.value(f"leading.supports.{key}")
        for key, value in values.items():
            b = b.with_value(key.strip(), value)
    else:
        raise ValueError(f"KIND {kind!r}: one of {', '.join(KINDS)}")
    return with_f_max(b, f_max)


SUPPORTS = ("start.radial", "start.tangential", "end.radial", "end.tangential")


def scaled(b, k: float):
    """``b`` with every length ×k, areas ×k², inertias ×k⁴, support springs ×k, f_max ×1/k."""
    from brakegen import params

    out = b
    for key in LENGTHS:
        out = out.with_value(key, b.value(key) * k)
    for shoe in ("shoe", "leading", "trailing"):
        for key, power in (("area", 2), ("inertia", 4), ("radius", 1)):
            if shoe == "shoe" or key in out._doc.get(shoe, {}):
                if shoe == "shoe" and key == "radius":
                    continue
                out = out.with_value(f"{shoe}.{key}", b.value(f"{shoe}.{key}") * k ** power)
    for key in params.SUPPORT_KEYS:
        v = b.value(key)
        if v:
            out = out.with_value(key, v * k)
    return with_f_max(out, b.model.ritz.f_max / k)


def with_f_max(b, f_max: float):
    """``b`` listing modes and onsets below ``f_max`` Hz (``with_value`` has no model.ritz keys)."""
    import dataclasses

    return dataclasses.replace(b, model=dataclasses.replace(
        b.model, ritz=dataclasses.replace(b.model.ritz, f_max=f_max)))


def mirrored(b):
    """``b`` mirrored in the drum's x axis, turning the other way (module docstring)."""
    import tomllib

    from brakegen import params
    from bench.hostile_inputs import dumps

    doc = tomllib.loads(b.to_toml())
    for shoe in ("leading", "trailing"):
        s, a = doc[shoe]["start"], doc[shoe]["arc"]
        doc[shoe]["start"] = (-s - a) % 360.0
        sup = doc[shoe].get("supports")
        if sup:
            doc[shoe]["supports"] = {{"start": "end", "end": "start"}[e]: v for e, v in sup.items()}
    doc["model"]["rotation"] = "reverse" if doc["model"].get("rotation", "forward") == "forward" else "forward"
    return with_f_max(params.loads(dumps(doc), "<mirrored>"), b.model.ritz.f_max)


#: Frequencies below this (Hz) are compared absolutely, to hz_rel × it: the onset of a slow
#: damped mode (0.66 Hz on seed 12's brake 5, 0.002 in μ from turning into two real roots)
#: carries the absolute round-off of the state matrix's small eigenvalues, ~1e-5 rad/s.
HZ_FLOOR = 10.0


def same_onsets(a, b, mu_rel: float, hz_rel: float, hz_scale: float = 1.0) -> bool:
    return len(a) == len(b) and all(
        abs(x.mu_c - y.mu_c) <= mu_rel * max(y.mu_c, 1e-3) and
        abs(x.frequency_hz - y.frequency_hz * hz_scale) <= hz_rel * max(x.frequency_hz, HZ_FLOOR)
        for x, y in zip(a, b))


def modes_ok(b, sys_) -> str | None:
    from brakegen import ritz_analysis as ra

    import scipy.linalg as sl

    lam = sl.eigvalsh(sys_.K0, sys_.M)
    if not np.all(np.isfinite(lam)):
        return "non-finite μ = 0 eigenvalue"
    if lam.min() < -1e-9 * abs(lam).max():
        return f"K0 indefinite: λ_min = {lam.min():.3e} (max {lam.max():.3e})"
    f = [m.frequency_hz for m in ra.natural_modes(b, sys_)]
    if any(not math.isfinite(x) or x < 0 for x in f):
        return f"bad natural frequency in {f[:5]}"
    return None


def _branch(prob, p: float, hz: float):
    """(σ, normalised growth g of :mod:`brakegen.stability.band`) of the upper-half eigenvalue
    nearest i·2π·``hz`` in the complex plane at p (balanced eigenvalues of the tracking solver's
    ``_Problem``). Nearest to the point on the imaginary axis, not nearest in frequency alone:
    an onset's eigenvalue sits on that axis, and after a damped pair's meeting its partner has
    the same frequency to 1e-8 (σ = −62 1/s against 0 — hostile_answers seed 3, S = 2 — where
    the nearest frequency picked the partner and called a right onset "not growing above").
    Ties (within 1e-6·|s|: a pair that has met, σ = ±a at one frequency) go to the larger σ —
    the member that grows (seed 4, paper S = 7: the decaying one was picked)."""
    from brakegen.stability.band import normalised_growth

    s = prob.s_of(prob.vals(p))
    g = normalised_growth(s)
    up = np.flatnonzero(s.imag >= 0)
    d = np.abs(s[up] - 2j * np.pi * hz)
    tie = up[d <= d.min() + 1e-6 * np.abs(s[up])]
    k = tie[int(np.argmax(s[tie].real))]
    return float(s[k].real), float(g[k])


def _is_onset(prob, p: float, hz: float, damped: bool) -> tuple[bool, bool]:
    """(growing just below p, growing just above p) by the solver's own two rules: a damped
    crossing is the root of σ; a mode neutral by the band (|g| ≤ NEUTRAL, undamped or
    negligibly damped) starts to grow at the band's edge g = NEUTRAL. An onset is either."""
    from brakegen.stability.band import NEUTRAL

    lo = _branch(prob, p * (1 - 1e-7), hz) if p > 0 else (-1.0, -1.0)
    hi = _branch(prob, p * (1 + 1e-7) + 1e-12, hz)
    if damped and lo[0] <= 0 < hi[0]:
        return False, True
    if lo[1] <= NEUTRAL < hi[1]:
        return False, True
    if lo[1] <= NEUTRAL and p > 0 and _meets(prob, p, hz) and _pair_growth(prob, p * (1 + 1e-3), hz) > NEUTRAL:
        # a pair meeting that grows beyond the band within 1e-3·p: the solver's third rule
        # (stability.onset._WEAK; for a damped brake since its pair-meeting refinement)
        return False, True
    return lo[1] > NEUTRAL, hi[1] > NEUTRAL


def _pair_growth(prob, p: float, hz: float) -> float:
    """The larger normalised growth g of the two upper-half eigenvalues nearest ``hz`` at p: a
    pair that has met is σ = ±a at one frequency, so the one nearest i·2π·hz (_branch) is
    either member (hostile_answers seed 6, paper S = 6: the decaying one, and a right onset at
    the meeting was called "not growing above")."""
    from brakegen.stability.band import normalised_growth

    s = prob.s_of(prob.vals(p))
    g = normalised_growth(s)
    up = np.flatnonzero(s.imag >= 0)
    k = up[np.argsort(np.abs(s[up].imag / (2 * np.pi) - hz))[:2]]
    return float(np.max(g[k]))


def _meets(prob, p: float, hz: float) -> bool:
    """Re (s1 − s2)² of the two upper-half eigenvalues nearest ``hz`` changes sign from − to +
    across p(1 ∓ 1e-6): a pair meets at p."""
    def d(q):
        s = prob.s_of(prob.vals(q))
        up = s[s.imag >= 0]
        k = np.argsort(np.abs(up.imag / (2 * np.pi) - hz))[:2]
        return float(((up[k[0]] - up[k[1]]) ** 2).real)
    return d(p * (1 - 1e-6)) < 0 < d(p * (1 + 1e-6))


def _traced_to(prob, p: float, hz: float, o, steps: int = 16) -> bool:
    """Whether the branch at ``hz`` at p, followed back (nearest eigenvalue, ``steps`` steps)
    to the tracking onset ``o`` at most 1e-3·p earlier, is the one ``o`` names (within
    max(1 Hz, 1e-4·f) there). A branch whose frequency moves fast meets the window of the other
    solver's onset at another frequency: seed 107 reverse brake 19, a damped crossing at
    μ 0.9681005 (330.8 Hz, σ = 0 by mpmath) that the dense scan places at 0.9681312, where the
    branch is at 329.0 Hz (−57 kHz per unit μ)."""
    if not (p * (1 - 1e-3) <= o.p <= p):
        return False
    s = 2j * np.pi * hz
    for q in np.linspace(p, o.p, steps + 1):
        vals = prob.s_of(prob.vals(q))
        s = vals[np.argmin(np.abs(vals - s))]
    return abs(abs(s.imag) / (2 * np.pi) - o.frequency_hz) < max(1.0, 1e-4 * o.frequency_hz)


def judge(sys_, got, ref) -> tuple[str, list[str]]:
    """"agree", "dense resolution", "tracking right" (every onset either solver lists that the
    other lacks or places elsewhere is settled for the tracking solver by the balanced
    eigenvalues of that branch at p(1 ∓ 1e-7)) or "DISAGREE" with the reasons."""
    from bench import ritz_onset_check
    from brakegen.stability.onset import _Problem

    verdict = ritz_onset_check.judge(sys_, got, ref)
    if verdict != "DISAGREE":
        return verdict, []
    prob = _Problem(sys_.M, sys_.K0, sys_.K1, sys_.C)
    damped = sys_.C is not None
    why = []
    from brakegen.stability.band import NEUTRAL

    for o in got:  # each tracking onset: not growing just below, growing just above
        below, above = _is_onset(prob, o.p, o.frequency_hz, damped)
        if below or not above:
            why.append(f"tracking onset {o.p:.7f} at {o.frequency_hz:.1f} Hz: growing below {below}, above {above}")
    for d in ref:  # each dense onset the tracking lacks: is that branch growing there, unlisted?
        if any(abs(o.frequency_hz - d.frequency_hz) < max(1.0, 1e-4 * d.frequency_hz) and
               abs(o.p - d.p) < 1e-3 * max(d.p, 1e-3) for o in got):
            continue
        q = d.p * (1 + 1e-6) + 1e-9
        if _branch(prob, q, d.frequency_hz)[1] > NEUTRAL and not any(
                (abs(o.frequency_hz - d.frequency_hz) < max(1.0, 1e-3 * d.frequency_hz)
                 or _traced_to(prob, d.p, d.frequency_hz, o)) and o.p <= q for o in got):
            why.append(f"dense onset {d.p:.7f} at {d.frequency_hz:.1f} Hz grows (balanced) and is not listed")
    return ("DISAGREE", why) if why else ("tracking right", [])


def main(n: int = 30, seed: int = 11, kind: str | None = None) -> int:
    from types import SimpleNamespace

    from brakegen import ritz_analysis as ra
    from brakegen.stability import solvers

    rng = np.random.default_rng(seed)
    rng_kind = np.random.default_rng([seed, 1])
    tally = {"agree": 0, "dense resolution": 0, "tracking right": 0, "DISAGREE": 0}
    per_style = {"undamped": 0, "damped": 0}
    laws = {"mirror": 0, "scale": 0, "modes": 0}
    bad = 0
    onsets, drawn = 0, 0
    t0 = time.perf_counter()
    while drawn < n:
        b = draw(rng)
        if b is None:
            continue
        drawn += 1
        if kind is not None:
            b = variant(b, kind, rng_kind)
        sys_ = ra.system(b)
        fm = b.model.ritz.f_max
        # (the matrices of the brake's friction direction, what `stability` solves: −K1 reversed)
        signed = SimpleNamespace(M=sys_.M, K0=sys_.K0, K1=b.model.friction_direction * sys_.K1, C=sys_.C)
        got = solvers.get("tracking").onsets(signed.M, signed.K0, signed.K1, signed.C, p_max=MU_MAX, f_max_hz=fm)
        ref = solvers.get("dense").onsets(signed.M, signed.K0, signed.K1, signed.C, p_max=MU_MAX, f_max_hz=fm)
        verdict, why = judge(signed, got, ref)
        tally[verdict] += 1
        onsets += len(ref)
        desc = (f"n = {sys_.n}, {'damped' if sys_.C is not None else 'undamped'}, f_max {fm:.0f}, "
                f"lining.E {b.value('lining.E'):.2e}, arcs {b.value('leading.arc'):.0f}/{b.value('trailing.arc'):.0f}")
        if verdict == "DISAGREE":
            bad += 1
            print(f"  brake {drawn} ({desc}): {verdict}\n"
                  f"    tracking {[(round(o.p, 7), round(o.frequency_hz, 1)) for o in got]}\n"
                  f"    dense    {[(round(o.p, 7), round(o.frequency_hz, 1)) for o in ref]}\n    " + "\n    ".join(why),
                  flush=True)
        mine = ra.onsets(b, MU_MAX, sys_)
        mir = ra.onsets(mirrored(b), MU_MAX)
        # (damped: the mirrored matrices are the same to round-off, not to the bit, and a slow
        # damped crossing moves as under scaling below — seed 21 brake 10: a 22 Hz band-edge
        # onset at μ 0.0168 1.2e-7 apart)
        if not same_onsets(mir, mine, 1e-7 if sys_.C is None else 1e-5, 1e-6):
            bad += 1
            laws["mirror"] += 1
            print(f"  brake {drawn} ({desc}): MIRROR\n    {[(o.mu_c, o.frequency_hz) for o in mine]}\n"
                  f"    {[(o.mu_c, o.frequency_hz) for o in mir]}", flush=True)
        k = float(rng.choice([0.3, 3.0]))
        sc = ra.onsets(scaled(b, k), MU_MAX)
        # damped: C of a near-rigid component mode (λ ≲ ε λ_max of its block) carries
        # √(ε λ_max) in ω, ~1e-8 of C, which moves a slow damped crossing by ~2e-6 (module doc)
        tol = 1e-6 if sys_.C is None else 1e-5
        if not same_onsets(sc, mine, tol, 1e-6, hz_scale=1 / k):
            bad += 1
            laws["scale"] += 1
            print(f"  brake {drawn} ({desc}): SCALE ×{k}\n    {[(o.mu_c, o.frequency_hz / k) for o in mine]}\n"
                  f"    {[(o.mu_c, o.frequency_hz) for o in sc]}", flush=True)
        if VERBOSE:
            print(f"  brake {drawn}: {desc}: {verdict}, {len(ref)} onsets ({time.perf_counter() - t0:.0f} s)", flush=True)
        msg = modes_ok(b, sys_)
        if msg:
            bad += 1
            laws["modes"] += 1
            print(f"  brake {drawn} ({desc}): MODES {msg}", flush=True)
    print(f"{n} unusual Ritz brakes (seed {seed}{', ' + kind if kind else ''}), {onsets} dense onsets for 0 <= mu <= {MU_MAX}: "
          + ", ".join(f"{k} {v}" for k, v in tally.items())
          + "; law failures " + ", ".join(f"{k} {v}" for k, v in laws.items())
          + f"; {time.perf_counter() - t0:.0f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:3]]
    sys.exit(main(*args, *sys.argv[3:4]))
