"""Shared check of the report section "What raises μ_c" (tests/test_report*.py): every sentence's
stated change of μ_c against central differences of μ_c computed here."""

from __future__ import annotations

import re

import numpy as np

SENTENCE = re.compile(r"^- \*\*(?P<label>.+?)\*\* \(μ_c = (?P<mu>[0-9.e+-]+) at (?P<f>[0-9.]+) Hz\): "
                      r"(?:(?P<verb>raise|lower) (?P<key>\S+) (?P<pct>[0-9.e+-]+) %|move (?P<akey>\S+) by "
                      r"(?P<deg>[+-][0-9.e+-]+)°) → μ_c (?P<effect>[+-][0-9.e+-]+) %")


def section(text: str, heading: str) -> str:
    return text.split(heading)[1].split("\n## ")[0]


def check(text: str, heading: str, brake, mu_c_of) -> int:
    """Each sentence of the section: the stated relative change of μ_c equals
    change·dμ_c/dp/μ_c with dμ_c/dp a central difference (step 1e-5 relative, 1e-4° for an
    angle) of ``mu_c_of(brake, frequency_hz, mu_c)`` — within the sentence's 3 digits — and is
    positive (the change raises μ_c). Returns the number of sentences checked."""
    part = section(text, heading)
    n = 0
    for line in part.splitlines():
        m = SENTENCE.match(line)
        if not m:
            continue
        mu, f = float(m["mu"]), float(m["f"])
        key = m["key"] or m["akey"]
        p = float(brake.value(key))
        if m["key"]:
            change = (1 if m["verb"] == "raise" else -1) * float(m["pct"]) / 100 * p
            h = 1e-5 * abs(p)
        else:
            change = float(m["deg"])
            h = 1e-4
        up, down = mu_c_of(brake.with_value(key, p + h), f, mu), mu_c_of(brake.with_value(key, p - h), f, mu)
        expected = 100 * (up - down) / (2 * h) * change / (0.5 * (up + down))
        stated = float(m["effect"])
        assert stated > 0, line
        assert abs(stated - expected) <= 6e-3 * abs(expected), (line, expected)
        n += 1
    assert n > 0, "no sentence in the section"
    return n


def nearest(found, f, mu):
    return min(found, key=lambda o: abs(np.log(o[1] / f)) + abs(o[0] - mu))[0]
