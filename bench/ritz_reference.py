"""The reference brake in the Ritz model, by the quadrature assembler: figures for the FE comparison.

Prints the μ = 0 frequencies below 10 kHz and every branch that becomes unstable for
0 ≤ μ ≤ 2 (μ_c, onset frequency, content), for a converged basis (drum orders 0…12
extensible, 6 flexural modes per family + rigid per shoe; free shoes unless --supported) with
friction at the contact surface (or --neutral).

Free shoes: a concentric shoe's rotation θ about the drum centre enters neither the lining gap
nor, therefore, any force (K + K_sup − L·A − μ·L·B has an identically zero θ column), so each
free shoe contributes an exact s = 0 for every μ — neutral, not divergent. Round-off makes
that root ±ε, which an onset search reads as divergence at μ = 0; so the stability figures
are computed on the quotient by those null coordinates (the rows and columns of M⁻¹K of the
free rotations deleted: the remaining eigenvalues are exactly the rest of the spectrum).

``flutter_onset`` sees the whole spectrum (to ~30 kHz for this basis, whose top modes are not
converged), so the first onset it finds may lie outside the band; the scan lists the band's.

Run: ``PYTHONPATH=src .venv/bin/python bench/ritz_reference.py [--neutral] [--supported]``.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import scipy.linalg as sl

from brakegen import params
from brakegen.layout import DofLayout
from brakegen.ritz_quadrature import assemble
from brakegen.stability import flutter_onset

MU_MAX = 2.0
F_MAX = 10_000.0
#: A pair counts as growing when Im λ / |λ| exceeds this (λ = s² root of K x = λ M x; 2·NEUTRAL
#: of brakegen.stability.band for s), or λ < 0 beyond round-off.
GROW = 1e-7


def quotient(system):
    """M⁻¹K0, M⁻¹K1 with the identically-null coordinates removed; the kept indices."""
    Minv = np.linalg.inv(system.M)
    A0, A1 = Minv @ system.K0, Minv @ system.K1
    null = [i for i in range(system.n) if not np.any(system.K0[:, i]) and not np.any(system.K1[:, i])]
    keep = np.array([i for i in range(system.n) if i not in null])
    return A0[np.ix_(keep, keep)], A1[np.ix_(keep, keep)], keep, null


def unstable(lam, scale):
    lam = np.asarray(lam)
    return (np.abs(lam.imag) > GROW * np.abs(lam)) | (lam.real < -GROW * scale)


def shares(system, x):
    lay = system.layout
    groups: dict[str, list[int]] = {}
    for i, d in enumerate(lay):
        if d.component == "drum":
            key = f"S{d.order}" + ("e" if d.kind in ("extensional", "breathing") else "")
        else:
            key = f"{d.component[0].upper()}{'r' if d.kind == 'rigid' else 'f'}"
        groups.setdefault(key, []).append(i)
    e = {k: float(np.real(np.conj(x[g]) @ system.M[np.ix_(g, g)] @ x[g])) for k, g in groups.items()}
    tot = sum(e.values())
    return {k: round(v / tot, 3) for k, v in sorted(e.items(), key=lambda kv: -kv[1]) if v / tot >= 0.05}


def full_vector(system, mu, keep, vec, lam):
    """The eigenvector of the full problem from the quotient's (null coordinates: θ = row·x/λ)."""
    Minv_K = np.linalg.solve(system.M, system.stiffness(mu))
    x = np.zeros(system.n, complex)
    x[keep] = vec
    null = np.setdiff1d(np.arange(system.n), keep)
    if null.size:
        x[null] = Minv_K[np.ix_(null, keep)] @ vec / lam
    return x


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--neutral", action="store_true", help="friction at the neutral axes")
    ap.add_argument("--supported", action="store_true",
                    help="anchor pin (1e9 N/m radial+tangential) at each shoe's start, 1e8 N/m tangential at its end")
    ap.add_argument("--orders", type=int, default=12)
    ap.add_argument("--modes", type=int, default=6)
    ap.add_argument("--grid", type=int, default=2001)
    a = ap.parse_args(argv)
    brake = params.reference("paper")
    layout = DofLayout.ritz(drum_orders=range(0, a.orders + 1),
                            shoe_modes={"symmetric": a.modes, "antisymmetric": a.modes, "rigid": True})
    supports = None
    if a.supported:
        pin = {"start": {"radial": 1e9, "tangential": 1e9}, "end": {"tangential": 1e8}}
        supports = {"leading": pin, "trailing": pin}
    system = assemble(brake, layout, friction_at="neutral" if a.neutral else "surface", supports=supports)
    print(f"layout n = {layout.size}; friction at {'neutral axes' if a.neutral else 'contact surface'}; "
          f"{'supported' if a.supported else 'free'} shoes")
    w2 = sl.eigh(system.K0, system.M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    print("mu = 0 frequencies below 10 kHz (Hz):")
    for i, (fi, wi) in enumerate(zip(f, w2)):
        if fi < F_MAX:
            x = sl.eigh(system.K0, system.M)[1][:, i]
            print(f"  {fi:9.2f}   {shares(system, x)}")
    print("content keys: S<n> drum flexural order n, S<n>e extensional/breathing, Lr/Tr leading/trailing rigid, "
          "Lf/Tf flexural (kinetic-energy shares of the diagonal blocks of M, >= 5 %)")

    A0, A1, keep, null = quotient(system)
    print(f"null coordinates (exact s = 0 for all mu): {[layout[i].label for i in null]}")
    onset = flutter_onset(np.eye(keep.size), A0, A1, p_max=MU_MAX)
    print(f"flutter_onset on the quotient: {onset}")

    scale = np.abs(np.linalg.eigvals(A0)).max()
    mus = np.linspace(0.0, MU_MAX, a.grid)

    def count(mu):
        lam = np.linalg.eigvals(A0 + mu * A1)
        lam = lam[np.sqrt(np.abs(lam)) / (2 * math.pi) < F_MAX]  # the stated band
        return int(unstable(lam, scale).sum()), lam

    prev, _ = count(0.0)
    print(f"scan {a.grid} points, 0 <= mu <= {MU_MAX}, roots below {F_MAX:g} Hz: growing at mu = 0: {prev}")
    for lo, hi in zip(mus[:-1], mus[1:]):
        c, _ = count(hi)
        if c > prev:
            base = count(lo)[0]
            a_, b_ = lo, hi
            for _ in range(50):
                m = 0.5 * (a_ + b_)
                if count(m)[0] > base:
                    b_ = m
                else:
                    a_ = m
            lam_a = np.linalg.eigvals(A0 + a_ * A1)
            w, v = np.linalg.eig(A0 + b_ * A1)
            grow = unstable(w, scale)
            # The new branch: the growing root nearest to a root of the stable side's coalescing pair.
            cand = np.where(grow)[0]
            dist = [np.min(np.abs(lam_a[unstable(lam_a, scale)] - w[k])) if unstable(lam_a, scale).any() else np.inf
                    for k in cand]
            k = cand[int(np.argmax(dist))]
            x = full_vector(system, b_, keep, v[:, k], w[k])
            s = np.sqrt(-w[k] + 0j)
            print(f"  onset mu_c = {b_:.6f}  f = {abs(s.imag) / (2 * math.pi):8.2f} Hz  "
                  f"{'flutter' if abs(w[k].imag) > 0 else 'divergence'}  content {shares(system, x)}")
        elif c < prev:
            print(f"  restabilisation between mu = {lo:.4f} and {hi:.4f} ({prev} -> {c} growing roots)")
        prev = c

    mu = brake.model.signed_friction
    w, v = np.linalg.eig(A0 + mu * A1)
    s_roots = np.sqrt(-w + 0j)
    s_roots = np.where(s_roots.imag < 0, -s_roots, s_roots)  # the root with ω ≥ 0 ...
    s_roots = s_roots.real * np.sign(s_roots.real) + 1j * s_roots.imag  # ... and σ ≥ 0 (pairs ±σ)
    order = np.argsort(-s_roots.real)
    print(f"growing modes below {F_MAX:g} Hz at the operating mu = {mu:g}:")
    for k in order:
        f_k = s_roots[k].imag / (2 * math.pi)
        if f_k < F_MAX and unstable(w[k:k + 1], scale)[0] and w[k].imag <= 0:  # one per conjugate pair
            x = full_vector(system, mu, keep, v[:, k], w[k])
            print(f"  f = {f_k:8.2f} Hz  sigma = {s_roots[k].real:8.2f} 1/s  content {shares(system, x)}")


if __name__ == "__main__":
    main()
