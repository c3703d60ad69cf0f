"""The whole-brake Ritz model (SPEC §10) for a chunk of designs: parameter rows → onsets.

:func:`evaluate` is the one call per chunk for ``basis = "ritz"`` (same outputs as
:func:`brakegen.studies.paper_batch.evaluate`), with no per-design parameter object:

1. :func:`designs` resolves the rows into a :class:`~brakegen.ritz_assembly.Designs` (one array
   per kernel parameter: the drum's rectangular form derived, ``shoe.*`` applied to both shoes
   unless a shoe overrides the key, L = E·b·r_c/h — :func:`brakegen.studies.paper_batch.design_columns`,
   the same resolution as a parameter file's) and the signed friction of each design, and
   :func:`supports` the support springs (the file's, a scattered ``<shoe>.supports.<end>.<direction>``
   one value per design);
2. :func:`brakegen.ritz_assembly.assemble_batch` builds every design's M, K, K_sup, A, B at once
   (generated block kernels; characteristic values solved vectorised; per-design springs
   added vectorised), in sub-batches of :data:`ASSEMBLY_BATCH` designs into one
   :class:`~brakegen.ritz_assembly.Buffers` (memory: 5·batch·n² doubles, reused);
3. per design, what ``brakegen stability`` does for that design's file
   (:func:`brakegen.ritz_analysis.onsets` / :func:`~brakegen.ritz_analysis.operating_modes`, of
   which this is the same computation on the batch's matrices): C of the design's damping
   ratios (the base brake's ``[model.damping]``, or the row's scattered ``model.damping.*``;
   :func:`~brakegen.ritz_analysis.damped`), every onset in
   0 ≤ |μ| ≤ μ_max in the design's friction direction below ``model.ritz.f_max`` (the
   "tracking" solver of :mod:`brakegen.stability.solvers`), the content of the mode at each
   onset, and the complex modes at the design's own friction.

Where the time goes (reference brake, 109 coordinates, one core, OPENBLAS_NUM_THREADS=1):
assembly ≈ 0.09 s per design alone, ≈ 3 ms in a batch; the onset scan ≈ 2.3 s for
μ_max = 2 (≈ 300 LAPACK ``eig``/``eigvals`` of the 109 × 109 state matrix, 90 % of the time),
≈ 1.0 s for μ_max = 0.64; the operating point ≈ 25 ms. So a study's cost is the onset scan:
``--mu-max`` the largest |μ| the study needs (the sampled friction's upper end) is the
lever that changes no answer (each onset below it is the one ``brakegen stability --mu-max``
gives). A modal truncation (the μ = 0 modes below a few f_max) was tried and not kept: on the
reference brake 7× faster with μ_c within 1e-3, but on a small basis (drum orders 0…4, one
shoe mode per family) it produced hundreds of spurious onsets.

Onset families are the mode content at the onset, labelled by its largest kinetic-energy group:
"drum S=<S>", "<shoe> rigid" or "<shoe> flexural" (shoe: leading, trailing).
"""

from __future__ import annotations

import math

import numpy as np

#: Designs assembled per assemble_batch call (5·batch·n² doubles: 24 MB for n = 109).
ASSEMBLY_BATCH = 32


def design_brake(brake, keys, row):
    """The validated brake of one design: ``brake`` with each key set to its value in ``row``."""
    for key, value in zip(keys, row):
        brake = brake.with_value(key, float(value))
    return brake


def family(content: dict) -> str:
    """The label of a mode's largest kinetic-energy group (module docstring)."""
    groups = {f"{s} {part}": content[f"{s}_{part}"] for s in ("leading", "trailing") for part in ("rigid", "flexural")}
    groups.update({f"drum S={S}": v for S, v in content["drum_orders"].items()})
    return max(groups, key=groups.get)


def designs(brake, keys, X):
    """(Designs, signed μ (n,), search direction (n,) ±1) of the rows of X (file units)."""
    from brakegen.layout import SHOES
    from brakegen.ritz_assembly import SHOE_FIELDS, Designs
    from brakegen.studies.paper_batch import design_columns

    X = np.asarray(X, dtype=float)
    cols = design_columns(brake, keys, X)
    a = cols["args"]
    values = {f"drum.{k}": a[f"drum_{k}"] for k in ("E", "rho", "area", "inertia", "radius")}
    prefix = {"trailing": "ss", "leading": "sp"}
    for shoe in SHOES:
        for f in SHOE_FIELDS:
            values[f"{shoe}.{f}"] = a[f"{prefix[shoe]}_{f}"]
    i = keys.index("lining.contact_radius") if "lining.contact_radius" in keys else None
    values["lining.contact_radius"] = X[:, i] if i is not None else np.full(len(X), brake.lining.contact_radius)
    values["lining.stiffness"] = cols["L"]
    return Designs(values, brake.model.method), cols["mu"], cols["direction"]


def supports(brake, keys, X) -> dict:
    """The support springs of the rows of X for :func:`~brakegen.ritz_assembly.assemble_batch`:
    ``{shoe: {end: {"radial", "tangential"}}}`` in N/m — the brake's ``[<shoe>.supports]``
    (numbers), each scattered support key (:data:`brakegen.params.SUPPORT_KEYS`) its column of
    X, one value per design. A scattered spring absent from the file (0, a free end) is the
    row's: that design has the spring (an end absent from the file too)."""
    from brakegen.params import SUPPORT_KEYS

    X = np.asarray(X, dtype=float)
    out = {shoe: {end: dict(springs) for end, springs in ends.items()}
           for shoe, ends in brake.model.ritz.supports_dict.items()}
    for i, key in enumerate(keys):
        if key in SUPPORT_KEYS:
            shoe, _, end, direction = key.split(".")
            out.setdefault(shoe, {}).setdefault(end, {})[direction] = X[:, i]
    return out


def _rows(springs: dict, lo: int, hi: int) -> dict:
    """:func:`supports` of the designs lo … hi − 1 (the arrays sliced, the numbers kept)."""
    return {shoe: {end: {d: (k[lo:hi] if isinstance(k, np.ndarray) else k) for d, k in ks.items()}
                   for end, ks in ends.items()} for shoe, ends in springs.items()}


def damping_ratios(brake, keys, X) -> list[dict]:
    """Per design (rows of X), the modal damping ratios {"drum", "leading", "trailing"}: the
    row's ``model.damping.*`` value where the key is scattered, else the brake's."""
    X = np.asarray(X, dtype=float)
    d = brake.model.damping
    cols = {c: X[:, keys.index(f"model.damping.{c}")] if f"model.damping.{c}" in keys
            else np.full(len(X), float(getattr(d, c))) for c in ("drum", "leading", "trailing")}
    return [{c: float(v[i]) for c, v in cols.items()} for i in range(len(X))]


def _one(sys, ratios, mu, direction, mu_max, f_max, max_evals=None):
    """(onsets [(μ_c, Hz, family)], σ_top, f_top, grows, (eigen-solves, unresolved intervals)
    of the onset scan) of one design's system, damped by its ``ratios``
    (:func:`damping_ratios`)."""
    from brakegen import ritz_analysis
    from brakegen.stability import complex_modes

    sys = ritz_analysis.damped(sys, ratios)
    scan = ritz_analysis.system_onsets(sys, direction, mu_max, f_max, max_evals)
    found = [(o.mu_c, o.frequency_hz, family(o.content)) for o in scan]
    # the operating point: the complex modes at the design's signed friction below f_max
    cm = complex_modes(sys.M, sys.stiffness(mu), sys.C)
    grows, g, f = operating_verdict(cm.s, f_max)
    return found, g, f, grows, (scan.evaluations, scan.unresolved)


def operating_verdict(s, f_max: float) -> tuple[bool, float, float]:
    """(grows, σ, f) at one operating point of the modes ``s`` (every mode's s = σ + iω, 1/s and
    rad/s; one per mode, ω ≥ 0): ``grows`` — some mode below ``f_max`` (Hz) is growing by the
    stated band of :mod:`brakegen.stability.band`, normalised over the whole spectrum exactly
    as the onset scan judges it (so a design is unstable at μ just past its onset, and not just
    below it); σ and f (Hz) of the fastest-growing such mode, or, when none grows, σ of the
    least-decaying mode below f_max and f = NaN (no squeal frequency to name). A fastest-
    growing σ alone is not the verdict: a near-rigid shoe mode at 20 Hz whose σ = 1e-3 1/s is
    inside the band (σ < 5e-8·0.01·|s|max) was "unstable" at every μ while the scan gave its
    onset at μ = 0.45 (a leading shoe on a 7 kN/m end spring; tests/test_montecarlo_ritz.py)."""
    from brakegen.stability.band import growing

    s = np.asarray(s, dtype=complex)
    inside = np.abs(s.imag) / (2 * math.pi) < f_max
    if not inside.any():
        return False, 0.0, math.nan
    grow = inside & growing(s)
    pool = grow if grow.any() else inside
    k = int(np.flatnonzero(pool)[np.argmax(s.real[pool])])  # (the first of equal σ)
    f = abs(float(s[k].imag)) / (2 * math.pi) if grow.any() else math.nan
    return bool(grow.any()), float(s[k].real) + 0.0, f


def evaluate(brake, keys, X, mu_max: float = 2.0, max_evals: int | None = None) -> dict:
    """Onsets and operating point of each design (rows of X); see paper_batch.evaluate. The
    onset columns are as many as the design with the most onsets has (NaN / "" padding).
    Also per design "scan_evaluations" and "unresolved" (int64): the onset scan's eigen-solves
    and the intervals it left unresolved at its budget ``max_evals`` (None: the scan's
    default, :data:`~brakegen.stability.onset.MAX_EVALS`)."""
    from brakegen import ritz_analysis
    from brakegen.layout import DofLayout
    from brakegen.ritz_assembly import Buffers, Designs, assemble_batch
    from brakegen.system import System

    X = np.asarray(X, dtype=float)
    n = len(X)
    r = ritz_analysis._ritz(brake)
    layout = DofLayout.ritz(drum_orders=r.drum_orders, drum=r.drum, shoe_modes=r.shoe_modes)
    D, mu, direction = designs(brake, keys, X)
    zeta = damping_ratios(brake, keys, X)
    springs = supports(brake, keys, X)
    per, growth, freq, unstable = [], np.zeros(n), np.full(n, np.nan), np.zeros(n, dtype=bool)
    evals, unresolved = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    # one set of output buffers for every sub-batch (no fresh memory per sub-batch; after the
    # first, only the structurally nonzero entries are written): each batch's matrices are
    # read-only views of them, used before the next sub-batch overwrites them
    buffers = Buffers(layout, min(ASSEMBLY_BATCH, n)) if n else None
    for lo in range(0, n, ASSEMBLY_BATCH):
        hi = min(lo + ASSEMBLY_BATCH, n)
        part = Designs({k: v[lo:hi] for k, v in D.values.items()}, D.method)
        batch = assemble_batch(part, layout, friction_at=r.friction_at, supports=_rows(springs, lo, hi) or None,
                               out=buffers)
        for j in range(hi - lo):
            own = [np.ascontiguousarray(getattr(batch, m)[j]) for m in ("M", "K", "K_sup", "A", "B")]
            sys = System(layout, *own, float(batch.L[j]), None)
            i = lo + j
            ons, g, f, grows, (evals[i], unresolved[i]) = _one(sys, zeta[i], float(mu[i]), float(direction[i]),
                                                               mu_max, r.f_max, max_evals)
            per.append(ons)
            growth[i], unstable[i], freq[i] = g, grows, f
    k = max([len(p) for p in per], default=0)
    on_mu = np.full((n, k), np.nan)
    on_hz = np.full((n, k), np.nan)
    fam = np.full((n, k), "", dtype="U32")
    for i, ons in enumerate(per):
        for j, (m, f, label) in enumerate(ons):
            on_mu[i, j], on_hz[i, j], fam[i, j] = m, f, label
    return {"onset_mu": on_mu, "onset_hz": on_hz, "onset_family": fam,
            "growth_rate": growth + 0.0, "frequency_hz": freq, "unstable": unstable,
            "scan_evaluations": evals, "unresolved": unresolved}
