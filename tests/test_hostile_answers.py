"""Wrong answers on unusual but valid brakes that bench/hostile_answers.py found, each checked
against an independent reference: the 30-digit mpmath eigenvalues of the state matrix (is the
system growing, has the pair met, at the μ a path reports?) and the dense scan
(stability.solvers "dense", which shares only the band with the other solvers)."""

from __future__ import annotations

import re
import warnings

import mpmath
import numpy as np
import pytest

from brakegen import analysis, params
from brakegen.assembly import assemble
from brakegen.stability import solvers
from brakegen.stability.band import NEUTRAL, normalised_growth

#: Shared by the paper brakes below: the reference brake's drum and [shoe].
_HEAD = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.1
wall = 0.024427
length = 0.055
[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.085273
area = 0.00033
inertia = 3.5135e-08
"""

#: bench/hostile_answers.py seed 1 (paper onsets): drum and leading shoe undamped, the trailing
#: shoe damped at ζ = 0.027, a soft lining. Each order's first onset is an undamped-like pair
#: meeting (σ ≈ ±1e-9 1/s of round-off before), which the solver took for a damped crossing.
_TRAILING_DAMPED = _HEAD + """
[leading]
start = 8.877617585703995
arc = 59.62448020794907
E = 82485655794.98674
[trailing]
start = 130.72148797342297
arc = 66.07197677137617
E = 522614787321.679
area = 0.00010827684635303092
[lining]
E = 7288513.803209637
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
basis = "paper"
field = "radial"
family = "antisymmetric"
order = 5
method = "exact"
drum_orders = [3, 4, 7]
friction = -0.9054601155793243
rotation = "reverse"
damping = { drum = 0.0, leading = 0.0, trailing = 0.02723225485450871 }
"""

#: bench/hostile_answers.py seed 1 (paper Monte-Carlo): a stiff lining, only the leading shoe
#: damped (ζ = 0.28).
_LEADING_DAMPED = _HEAD + """
[leading]
start = -2.6427234655574523
arc = 41.37004109648592
inertia = 3.095435552824122e-08
[trailing]
start = 276.68539635951925
arc = 57.75906607432511
area = 0.0006614850159147837
inertia = 1.8820645953081485e-08
[lining]
E = 29607389202.21696
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
basis = "paper"
field = "radial"
family = "antisymmetric"
order = 4
method = "improved"
drum_orders = [3, 4, 6]
friction = -0.10427410120715042
rotation = "forward"
damping = { drum = 0.0, leading = 0.2793513455463444, trailing = 0.0 }
"""


def _state_eigs_mp(M, K, C, dps: int = 30) -> np.ndarray:
    """Every s of M s² + C s + K = 0: the state matrix's eigenvalues in mpmath at ``dps`` digits."""
    n = M.shape[0]
    with mpmath.workdps(dps):
        Mi = mpmath.matrix(M.tolist()) ** -1
        MK = Mi * mpmath.matrix(K.tolist())
        MC = Mi * mpmath.matrix((np.zeros((n, n)) if C is None else C).tolist())
        A = mpmath.zeros(2 * n, 2 * n)
        for i in range(n):
            A[i, n + i] = 1
            for j in range(n):
                A[n + i, j] = -MK[i, j]
                A[n + i, n + j] = -MC[i, j]
        return np.array([complex(e) for e in mpmath.eig(A, left=False, right=False)])


def _pair_d(s: np.ndarray, hz: float) -> float:
    """Re (s1 − s2)² of the two upper-half eigenvalues nearest ``hz``: < 0 while they are apart
    in frequency (σ ≈ 0), > 0 once they have met and split in σ."""
    up = s[s.imag >= 0]
    k = np.argsort(np.abs(up.imag / (2 * np.pi) - hz))[:2]
    return float(((up[k[0]] - up[k[1]]) ** 2).real)


def test_a_neutral_pair_of_a_brake_damped_elsewhere_meets_at_its_onset():
    """Drum and leading shoe undamped, the trailing shoe damped: each order's onset is a pair of
    the undamped part meeting (σ round-off ±1e-9 1/s until then, then √(μ − μ_c)). The solver
    refined it as a damped crossing — brentq on σ's round-off — and reported μ_c up to 1.3e-4
    early (S = 3: 0.1349719 for 0.1349743). Now: the pair is apart at μ_c(1 − 1e-6) and has met
    at μ_c(1 + 1e-6) (mpmath), and the dense scan agrees to 1e-8."""
    b = params.loads(_TRAILING_DAMPED, "<trailing shoe damped>")
    sign = b.model.friction_direction
    for model, o in zip(assemble(b), analysis.critical_friction(b, mu_max=2.0)):
        K1 = sign * model.friction_stiffness
        assert o.mu_critical is not None
        mu = o.mu_critical
        for f, sign_d in ((1 - 1e-6, -1), (1 + 1e-6, 1)):
            s = _state_eigs_mp(model.M, model.lining_stiffness + mu * f * K1, model.C)
            assert np.sign(_pair_d(s, o.frequency_hz)) == sign_d, (model.S, mu, f)
        dense = solvers.get("dense").first(model.M, model.lining_stiffness, K1, model.C, p_max=2.0)
        assert dense.p == pytest.approx(mu, rel=1e-8)
        assert dense.frequency_hz == pytest.approx(o.frequency_hz, abs=1e-3)


def _growing_mp(model, mu: float) -> bool:
    s = _state_eigs_mp(model.M, model.stiffness(mu), model.C)
    return bool(np.any(normalised_growth(s) > NEUTRAL))


def test_a_monte_carlo_design_with_an_undamped_component_has_its_onsets():
    """Only the leading shoe damped: the batched study bisected a damped bracket on σ > 0, which
    the undamped drum's and trailing shoe's round-off σ satisfy at once — every onset came out
    as the scan node below it (0.5, 0.5625, 0.421875 for 0.50762, 0.57417, 0.42716). Now each
    onset is the μ where the brake starts to grow (mpmath: not growing at μ_c(1 − 1e-6), growing
    at μ_c(1 + 1e-6)), and its frequency that of `brakegen stability` to 0.1 Hz."""
    from brakegen.studies import paper_batch

    b = params.loads(_LEADING_DAMPED, "<leading shoe damped>")
    out = paper_batch.evaluate(b, ["friction"], np.array([[b.model.friction]]), 2.0)
    single = analysis.critical_friction(b, mu_max=2.0)
    mu0 = b.model.friction_direction
    for j, (model, o) in enumerate(zip(assemble(b), single)):
        mu_c = float(out["onset_mu"][0, j])
        assert not _growing_mp(model, mu0 * mu_c * (1 - 1e-6)), (model.S, mu_c)
        assert _growing_mp(model, mu0 * mu_c * (1 + 1e-6)), (model.S, mu_c)
        assert float(out["onset_hz"][0, j]) == pytest.approx(o.frequency_hz, abs=0.1)  # (bench target)


def test_an_undamped_design_beside_damped_ones_has_its_own_onsets():
    """A study scattering model.damping.leading over a range that includes 0: the design at 0
    was given C = 0 and treated as damped, so its onsets depended on its companions (the scan
    node below each onset, 0.484375 for 0.49931). Now they are the dense scan's of the undamped
    brake to 1e-8, with or without damped companions."""
    from brakegen.studies import paper_batch

    text = re.sub(r"(?m)^damping = .*$", "damping = { drum = 0.0, leading = 0.0, trailing = 0.0 }", _LEADING_DAMPED)
    text = text.replace("arc = 41.37004109648592", "arc = 41.68524147878854").replace(
        "E = 29607389202.21696", "E = 783639186.524188").replace("friction = -0.10427410120715042",
                                                                "friction = 0.08492716141818435")
    b = params.loads(text, "<undamped>")
    sign = b.model.friction_direction
    ref = [solvers.get("dense").first(m.M, m.lining_stiffness, sign * m.friction_stiffness, None, p_max=2.0).p
           for m in assemble(b)]
    for X in ([[0.0]], [[0.0], [0.2]], [[0.2], [0.0], [0.05]]):
        X = np.array(X)
        out = paper_batch.evaluate(b, ["model.damping.leading"], X, 2.0)
        i = int(np.flatnonzero(X[:, 0] == 0.0)[0])
        assert out["onset_mu"][i] == pytest.approx(ref, rel=1e-8), X.tolist()


def _undamped_hz(b, pairs) -> np.ndarray:
    """The undamped μ = 0 frequencies (Hz) of (drum order, mode number) pairs, eigvalsh(K0, M)."""
    import scipy.linalg as sl

    f = {m.S: np.sqrt(sl.eigvalsh(m.lining_stiffness, m.M)) / (2 * np.pi) for m in assemble(b)}
    return np.array([f[S][i - 1] for S, i in pairs])


def test_a_fit_held_at_its_bound_gives_no_standard_error(cli, tmp_path):
    """Frequencies no lining modulus fits (the S = 3 drum mode measured at 1500 Hz, 2651 Hz in the
    model): the fit ends at the lower bound start/100 and printed lining.E = 3e6 ± 8.9e7 Pa — the
    covariance of an interior optimum, no uncertainty of a value the data pull past its bound.
    Now: at_bound "lower", no standard error; the bound is active by the cost itself (lower just
    beyond it, higher just inside, from eigvalsh of the fitted file), and the model frequencies
    printed are the fitted file's."""
    import json

    from conftest import paper_params

    measured = tmp_path / "m.csv"
    measured.write_text("frequency_hz,drum_order\n900,2\n5000,2\n1500,3\n")
    out = tmp_path / "fitted.toml"
    r = cli("fit", "--params", paper_params(), "--measured", measured, "--free", "lining.E", "--json", "--out", out)
    assert r.status == 0, r.stderr
    res = json.loads(r.stdout)
    [e] = res["fitted"]
    lo = e["start"] / 100
    assert e["value"] == pytest.approx(lo, rel=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (lining.E = 3e6 is below the plausible range: the point)
        fitted = params.load(str(out))
    pairs = [(p["drum_order"], p["mode"]) for p in res["pairs"]]
    fm = np.array([p["frequency_hz"] for p in res["pairs"]])

    def cost(E):
        return float(np.sum(((_undamped_hz(fitted.with_value("lining.E", E), pairs) - fm) / fm) ** 2))

    assert cost(0.99 * lo) < cost(lo) < cost(1.01 * lo)  # the data pull it past the bound
    assert np.allclose([p["model_hz"] for p in res["pairs"]], _undamped_hz(fitted, pairs), rtol=1e-9)
    assert e["at_bound"] == "lower" and e["std_error"] is None
    text = cli("fit", "--params", paper_params(), "--measured", measured, "--free", "lining.E")
    assert "at its lower bound" in text.stdout


#: bench/hostile_answers.py seed 1 (paper Monte-Carlo): only the trailing shoe damped; S = 4's
#: slow damped crossing has σ = 0 1.06e-3·μ before it clears the band.
_SLOW_CROSSING = _HEAD + """
[leading]
start = -11.89954702822336
arc = 149.6601554402502
E = 231954030349.81256
[trailing]
start = 227.29363247110342
arc = 113.89628675380614
E = 392476673985.432
inertia = 8.277797337098864e-08
[lining]
E = 6927111313.047679
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
basis = "paper"
field = "paper"
family = "antisymmetric"
order = 2
method = "improved"
drum_orders = [2, 4, 5]
friction = -0.5228480849936414
rotation = "reverse"
damping = { drum = 0.0, leading = 0.0, trailing = 0.05465592259596059 }
"""


def test_a_slow_damped_crossing_is_refined_in_the_same_window_by_every_path():
    """A damped crossing is refined to σ = 0 within 1e-3·μ before the band's edge, else the edge
    is the onset. The adaptive solver's step-back ended anywhere between 1e-3 and 2e-3·μ (where
    its doubling happened to stop): S = 4 here came out 0.1412665 (σ = 0, 1.06e-3·μ back) from
    `brakegen stability` and 0.1414164 (the edge) from the batched study and the dense scan.
    Now both give the edge — mpmath: σ of that mode is still > 0 at μ_c(1 − 1e-3), so no root
    lies in the window — and equal the dense scan to 1e-9."""
    from brakegen.studies import paper_batch

    b = params.loads(_SLOW_CROSSING, "<slow crossing>")
    sign = b.model.friction_direction
    model = assemble(b)[1]
    o = analysis.critical_friction(b, mu_max=2.0)[1]
    assert model.S == o.S == 4
    dense = solvers.get("dense").first(model.M, model.lining_stiffness, sign * model.friction_stiffness, model.C,
                                       p_max=2.0)
    assert o.mu_critical == pytest.approx(dense.p, rel=1e-9)
    out = paper_batch.evaluate(b, ["friction"], np.array([[b.model.friction]]), 2.0)
    assert float(out["onset_mu"][0, 1]) == pytest.approx(dense.p, rel=1e-9)
    s = _state_eigs_mp(model.M, model.stiffness(sign * o.mu_critical * (1 - 1e-3)), model.C)
    up = s[s.imag > 0]
    branch = up[np.argmin(np.abs(up.imag / (2 * np.pi) - o.frequency_hz))]
    assert branch.real > 0  # still growing (below the band) at the window's start: no σ = 0 in it


#: bench/hostile_answers.py seed 1 (sensitivity): only the trailing shoe damped (ζ = 0.26 %), a
#: soft lining; its S = 7 onset (μ_c = 0.1253, 16.6 kHz) is a pair meeting.
_SOFT_TRAILING_DAMPED = _HEAD + """
[leading]
start = 27.662558556946664
arc = 126.12568758189934
E = 80193879540.78331
area = 0.00012815567726348097
[trailing]
start = 171.11481934018806
arc = 158.34940242837953
area = 0.00036094820487063504
[lining]
E = 10426079.282776989
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
basis = "paper"
field = "paper"
family = "antisymmetric"
order = 3
method = "improved"
drum_orders = [5, 6, 7]
friction = -0.42836337428919946
rotation = "reverse"
damping = { drum = 0.0, leading = 0.0, trailing = 0.002625233149918109 }
"""


@pytest.mark.parametrize("key", ["lining.thickness", "leading.arc", "drum.wall"])
def test_sensitivity_of_a_pair_meeting_is_that_of_the_onset(key):
    """Onsets that are pair meetings (Onset.growth_law "sqrt"), which the crossing formula
    dμ_c = −Re ∂s/∂p / Re ∂s/∂μ does not describe: dμ_c/dp and df/dp of ``brakegen
    sensitivity`` = central differences (steps 1e-4 and 5e-5 of p, Richardson) of the onsets
    ``brakegen stability`` finds for the brake with p moved, to 1 % of the normalised value (or
    1e-4 absolute). The crossing formula gave no derivative for this file (its eigenvalue
    "defective") and, for the harness's draw of the same brake, S = 7's dμ_c/d(drum.wall) 21 %
    and dμ_c/d(lining.thickness) 2 % off."""
    from brakegen.sensitivity import onsets as sens

    brake = params.loads(_SOFT_TRAILING_DAMPED)
    p = float(brake.value(key))
    rows = {r.label: r for r in sens.onset_sensitivities(brake, [key], mu_max=2.0) if not r.note}
    assert rows
    for label, r in rows.items():
        S = int(label.split("=")[1])

        def onset(value):
            o = next(o for o in analysis.critical_friction(brake.with_value(key, value), mu_max=2.0) if o.S == S)
            return np.array([o.mu_critical, o.frequency_hz])

        d1, d2 = ((onset(p + h) - onset(p - h)) / (2 * h) for h in (1e-4 * p, 0.5e-4 * p))
        fd = d2 + (d2 - d1) / 3
        [s] = r.sensitivities
        for got, want, scale in ((s.d_mu_c, fd[0], p / r.mu_c), (s.d_frequency_hz, fd[1], p / r.frequency_hz)):
            assert abs(scale * (got - want)) <= 1e-4 + 1e-2 * abs(scale * want), (label, key, got, want)


#: bench/hostile_answers.py seed 2 (paper onsets): one shoe weakly damped, the rest undamped; a
#: pair veers near a meeting and one member's σ crosses 0 while it bends (g from −5e-9 to
#: +5e-8 over 1e-4·μ) — (brake, drum order of that onset).
_BENDING = [(_HEAD + """
[leading]
start = -18.213589400793346
arc = 50.00881367384714
area = 0.00010787924307677281
[trailing]
start = 47.27838154593528
arc = 117.8333978198445
inertia = 8.733718051419572e-08
[lining]
E = 25292487373.47653
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
basis = "paper"
field = "paper"
family = "symmetric"
order = 3
method = "exact"
drum_orders = [2, 4, 8]
friction = -0.5906024009929627
rotation = "forward"
damping = { drum = 0.0, leading = 0.0033688955046148354, trailing = 0.0 }
""", 4), (_HEAD + """
[leading]
start = -4.799685764779866
arc = 119.15720480396703
area = 0.00010755095226317253
[trailing]
start = 123.80376972818131
arc = 94.0887084395317
area = 0.00010142954970390937
[lining]
E = 5032351377.512367
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
basis = "paper"
field = "paper"
family = "antisymmetric"
order = 3
method = "okamura"
drum_orders = [4, 6, 8]
friction = 0.92094366156078
rotation = "forward"
damping = { drum = 0.0, leading = 0.0, trailing = 0.002761060683059195 }
""", 8)]


@pytest.mark.parametrize("case", range(len(_BENDING)))
def test_a_damped_crossing_that_bends_is_placed_at_its_root(case):
    """A damped branch whose σ crosses 0 less than linearly (its decay mirrored about the root a
    twentieth of its growth at the band's edge, not the tenth the crossing test asked) was passed
    over for the band's edge, 4.5e-5·μ and 7.8e-4·μ late, by `brakegen stability` and the batched
    study alike. Now both place it at σ = 0 — mpmath: nothing grows at μ_c(1 − 1e-6), that
    branch's σ is < 0 there and > 0 at μ_c(1 + 1e-6) — ahead of the band's edge."""
    from brakegen.studies import paper_batch

    text, S = _BENDING[case]
    b = params.loads(text, "<bending crossing>")
    sign = b.model.friction_direction
    j = list(b.model.drum_orders).index(S)
    model = assemble(b)[j]
    o = analysis.critical_friction(b, mu_max=2.0)[j]
    mu = o.mu_critical

    def branch(f):
        s = _state_eigs_mp(model.M, model.stiffness(sign * mu * f), model.C)
        up = s[s.imag > 0]
        return s, up[np.argmin(np.abs(up.imag / (2 * np.pi) - o.frequency_hz))]
    s_lo, lo = branch(1 - 1e-6)
    _, hi = branch(1 + 1e-6)
    assert lo.real < 0 < hi.real, (mu, lo, hi)
    assert not np.any(normalised_growth(s_lo) > NEUTRAL)
    # ahead of the band's edge: σ of that branch still below the band at μ_c(1 + 1e-6)
    assert normalised_growth(np.array([hi] + list(s_lo)))[0] < NEUTRAL
    out = paper_batch.evaluate(b, ["friction"], np.array([[b.model.friction]]), 2.0)
    assert float(out["onset_mu"][0, j]) == pytest.approx(mu, rel=1e-9)


#: bench/hostile_answers.py seed 8 (sensitivity): undamped, a soft lining (1.7e6 Pa) — S = 7's
#: pair meets at μ = 0.273993 (mpmath) but grows so slowly that it clears the band (g > NEUTRAL)
#: only 1.1e-3·μ later: its onset is the band's edge, μ_c = 0.2742994.
_WEAK_UNDAMPED = _HEAD + """
[leading]
start = -7.81285991688015
arc = 109.06566496760934
[trailing]
start = 157.1482977213639
arc = 46.84763183014105
E = 572835912125.879
inertia = 4.096219380241247e-08
[lining]
E = 1661892.4841655376
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
basis = "paper"
field = "radial"
family = "antisymmetric"
order = 1
method = "okamura"
drum_orders = [4, 5, 7]
friction = -0.2532528717669762
rotation = "forward"
damping = { drum = 0.0, leading = 0.0, trailing = 0.0 }
"""


def test_an_undamped_onset_on_the_bands_edge_has_the_sensitivity_of_that_edge():
    """An undamped pair so weakly coupled that it grows beyond the band more than 1e-3·μ after it
    meets has its onset on the band's edge, which moves unlike the meeting: the coalescence
    formula (dμ_c = −Δ_p/Δ_μ, Δ the pair's discriminant, here evaluated off its root) gave
    dμ_c/d(drum.wall) = 0.1756, the meeting itself moves by 0.1476 (mpmath) and the onset by
    0.2145. Checked against central differences (steps 1e-4 and 5e-5 of p, Richardson) of the
    dense scan's onsets (stability.dense, no tracking, no derivatives) to 1e-3 of the normalised
    value; and that the onset is that edge — mpmath at 30 digits: the pair has met (Re (s1 −
    s2)² > 0) by μ_c(1 − 1.05e-3), nothing grows beyond the band at μ_c(1 − 1e-6), it does at
    μ_c(1 + 1e-6) — which the solver says (growth_law "edge")."""
    from brakegen.sensitivity import onsets as sens
    from brakegen.stability import flutter_onset
    from brakegen.stability.dense import dense_onset

    key, S = "drum.wall", 7
    b = params.loads(_WEAK_UNDAMPED, "<weak undamped pair>")
    sign = b.model.friction_direction
    j = list(b.model.drum_orders).index(S)
    model = assemble(b)[j]
    [r] = [r for r in sens.onset_sensitivities(b, [key], mu_max=2.0) if r.label == f"S = {S}"]
    mu = r.mu_c
    o = flutter_onset(model.M, model.lining_stiffness, sign * model.friction_stiffness, model.C, p_max=2.0)
    assert o.p == pytest.approx(mu, rel=1e-9) and o.growth_law == "edge"
    up = _state_eigs_mp(model.M, model.stiffness(sign * mu * (1 - 1.05e-3)), model.C)
    assert _pair_d(up, r.frequency_hz) > 0
    lo = _state_eigs_mp(model.M, model.stiffness(sign * mu * (1 - 1e-6)), model.C)
    hi = _state_eigs_mp(model.M, model.stiffness(sign * mu * (1 + 1e-6)), model.C)
    assert not np.any(normalised_growth(lo) > NEUTRAL) and np.any(normalised_growth(hi) > NEUTRAL)

    p = float(b.value(key))

    def onset(value):
        m = assemble(b.with_value(key, value))[j]
        d = dense_onset(m.M, m.lining_stiffness, sign * m.friction_stiffness, m.C, p_max=2.0)
        return np.array([d.p, d.frequency_hz])

    d1, d2 = ((onset(p + h) - onset(p - h)) / (2 * h) for h in (1e-4 * p, 0.5e-4 * p))
    fd = d2 + (d2 - d1) / 3
    [s] = r.sensitivities
    for got, want, scale in ((s.d_mu_c, fd[0], p / mu), (s.d_frequency_hz, fd[1], p / r.frequency_hz)):
        assert abs(scale * (got - want)) <= 1e-4 + 1e-3 * abs(scale * want), (got, want)


#: bench/hostile_answers.py seed 12 (sensitivity): a 12-DOF Ritz brake, undamped, whose trailing
#: shoe (supported by one tangential and one radial spring) diverges at μ_c = 0.805 (0 Hz).
_DIVERGING_RITZ = _HEAD + """
[leading]
start = 25.92153465813452
arc = 41.19972290687092
E = 249600406524.30832
supports = { start = { radial = 0.0, tangential = 209180.7814658065 }, end = { tangential = 0.0, radial = 0.0 } }
[trailing]
start = 74.46250257188208
arc = 156.3333056459507
inertia = 1.0656179534348226e-08
supports = { start = { tangential = 371982.9886324784, radial = 0.0 }, end = { radial = 7555277.266980184, tangential = 0.0 } }
[lining]
E = 2662307.541432487
thickness = 0.005
width = 0.045
contact_radius = 0.1
[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = -0.954726512168445
rotation = "reverse"
damping = { drum = 0.0, leading = 0.0, trailing = 0.0 }
basis = "ritz"
ritz = { drum_max_order = 3, drum = "inextensible", shoe_modes = { symmetric = 0, antisymmetric = 1, rigid = true }, friction_at = "surface", f_max = 961.7203792313112 }
"""


def test_the_sensitivity_of_a_divergence_is_that_of_det_k():
    """A divergence (a real root through s = 0) happens where det(K0 + μK1) = 0, whatever M and
    C: `sensitivity` took it for an undamped coalescence at ω² = 0 and differentiated the
    discriminant of that root and its neighbour — dμ_c/d(leading.arc) −0.183 where the onset
    does not move (3e-8), df/dp 11.9 Hz/° of an onset that stays at 0 Hz. Checked against
    mpmath at 30 digits (the state matrix has no real root at μ_c(1 − 1e-7), a pair ±s real at
    μ_c(1 + 1e-7): the divergence is at μ_c) and central differences (steps 1e-4·p or 1e-3°,
    and half, Richardson) of the root of det(K0 + μK1) on the re-assembled brakes (scipy's
    eigenvalues of the pencil K0 x = −μK1 x: no tracking, no derivative formula)."""
    from conftest import pencil_real_roots

    from brakegen import ritz_analysis as ra
    from brakegen.sensitivity import onsets as sens

    keys = ["leading.arc", "lining.E", "trailing.E"]
    b = params.loads(_DIVERGING_RITZ, "<diverging Ritz brake>")
    sign = b.model.friction_direction
    [r] = [r for r in sens.onset_sensitivities(b, keys, mu_max=1.0) if r.frequency_hz == 0.0]
    mu = r.mu_c
    sys_ = ra.system(b)
    for f, real_pair in ((1 - 1e-7, False), (1 + 1e-7, True)):
        s = _state_eigs_mp(sys_.M, sys_.stiffness(sign * mu * f), None)
        real = s[np.abs(s.imag) <= 1e-9 * np.abs(s)]
        assert bool(len(real) > 0 and real.real.max() > 0) == real_pair, (f, real)

    def root(bb) -> float:
        m = ra.system(bb)
        w = pencil_real_roots(m.K0, sign * m.K1, rtol=1e-12)
        return float(w[np.argmin(np.abs(w - mu))])

    assert root(b) == pytest.approx(mu, rel=1e-9)
    for s in r.sensitivities:
        p = float(b.value(s.key))
        h0 = 1e-3 if s.key.endswith(".arc") else 1e-4 * p
        d1, d2 = ((root(b.with_value(s.key, p + h)) - root(b.with_value(s.key, p - h))) / (2 * h)
                  for h in (h0, 0.5 * h0))
        want = d2 + (d2 - d1) / 3
        assert abs(p / mu * (s.d_mu_c - want)) <= 1e-4 + 1e-3 * abs(p / mu * want), (s.key, s.d_mu_c, want)
        assert s.d_frequency_hz == 0.0, (s.key, s.d_frequency_hz)
