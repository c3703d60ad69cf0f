"""``brakegen stability`` against the dense brute-force scan on random plausible brakes (issue 7).

A fixed-seed draw of bench/onset_check.py (arcs, starts, moduli, lining, damping 0…0.05 per
component, shoe orders 1…5, both fields and families): the same drum orders unstable, μ_c within
1e-6 and onset frequencies within 0.1 Hz. ``make bench`` runs the full draw of 200 brakes.
"""

import numpy as np

from bench import onset_check


def test_random_brakes_agree_with_dense_scan():
    rng = np.random.default_rng(7)
    brakes = [onset_check.draw(rng) for _ in range(16)]
    failures = []
    c = onset_check.compare(brakes, failures)
    assert c.orders == 64 and c.unstable_dense > 10  # the draw exercises onsets, not only None
    assert c.ok, failures
