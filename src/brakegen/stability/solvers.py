"""One protocol for the onset solvers: every onset of M ẍ + C ẋ + (K0 + p K1) x = 0 on [0, p_max].

Conventions: see :mod:`brakegen.stability`; what "growing" means: :mod:`brakegen.stability.band`.

A solver is selected by name (:func:`get`):

- ``"tracking"`` — :func:`~brakegen.stability.flutter_onsets`: branches followed along p with
  first-order predictions (eigenvalue derivatives from left/right eigenvectors, coalescing pairs
  through their symmetric functions), intervals halved only where the predictions fail, each
  onset refined by ``brentq`` on eigenvalues only. The one callers use.
- ``"dense"`` — :func:`~brakegen.stability.dense.dense_onsets`: 2001 state-space ``eigvals``
  on a uniform grid, bisected; shares nothing with the tracking solver but the band. The check
  (tests, ``make bench``) and the baseline it is timed against; it fills only ``p``, ``omega``,
  ``frequency_hz``, ``mechanism``, ``start`` ("already" at p = 0, else "interior") and
  ``evaluations`` of :class:`~brakegen.stability.Onset` (``modes`` None, growth coefficient NaN).

Both take ``f_max_hz`` (Hz, or None): the onsets of modes with |Im s|/2π ≤ f_max_hz only (the
tracking solver then resolves only the branches near that band; the dense scan computes all and
keeps those below it), and ``first_only`` in ``onsets`` (the first onset alone, at most one).
``onsets`` returns an :class:`~brakegen.stability.Onsets` list: the tracking solver's carries its
eigen-solves and the intervals it left unresolved at its budget (``get("tracking",
max_evals=N)``; default :data:`~brakegen.stability.onset.MAX_EVALS`, first only
:data:`~brakegen.stability.onset.MAX_EVALS_FIRST`) — 0 for the dense scan, which has none.
"""

from __future__ import annotations

import math
from typing import Protocol

from brakegen.errors import InputError
from brakegen.stability.onset import Onset, Onsets, flutter_onset, flutter_onsets


class OnsetSolver(Protocol):
    """What a solver provides: ``onsets`` (every onset, ascending p) and ``first`` (the first
    one, or None when nothing grows on [0, p_max])."""

    name: str

    def onsets(self, M, K0, K1, C=None, *, p_max: float = 2.0,
               f_max_hz: float | None = None, first_only: bool = False) -> Onsets: ...

    def first(self, M, K0, K1, C=None, *, p_max: float = 2.0,
              f_max_hz: float | None = None) -> Onset | None: ...


class Tracking:
    """:func:`~brakegen.stability.flutter_onsets` / :func:`~brakegen.stability.flutter_onset`."""

    name = "tracking"

    def __init__(self, max_evals: int | None = None):
        self.max_evals = max_evals  # None: the scan's own default

    def onsets(self, M, K0, K1, C=None, *, p_max=2.0, f_max_hz=None, first_only=False) -> Onsets:
        return flutter_onsets(M, K0, K1, C, p_max=p_max, f_max_hz=f_max_hz, max_evals=self.max_evals,
                              first_only=first_only)

    def first(self, M, K0, K1, C=None, *, p_max=2.0, f_max_hz=None) -> Onset | None:
        if self.max_evals is None:
            return flutter_onset(M, K0, K1, C, p_max=p_max, f_max_hz=f_max_hz)
        return flutter_onset(M, K0, K1, C, p_max=p_max, f_max_hz=f_max_hz, max_evals=self.max_evals)


class Dense:
    """:func:`~brakegen.stability.dense.dense_onsets` on ``n_grid`` points (default 2001)."""

    name = "dense"

    def __init__(self, n_grid: int = 2001):
        self.n_grid = n_grid

    def _run(self, M, K0, K1, C, p_max, f_max_hz, first_only) -> list[Onset]:
        from brakegen.stability.dense import dense_onsets

        found = dense_onsets(M, K0, K1, C, p_max, self.n_grid, first_only=first_only and f_max_hz is None,
                             f_max_hz=f_max_hz)
        out = []
        for d in found:
            if f_max_hz is not None and not d.frequency_hz <= f_max_hz:
                continue
            omega = 2 * math.pi * float(d.frequency_hz)
            out.append(Onset(float(d.p), omega, float(d.frequency_hz), None,
                             "flutter" if omega > 0 else "divergence",
                             "already" if d.p == 0 else "interior",
                             "sqrt" if C is None else "linear", math.nan, int(d.evaluations)))
        return out

    def onsets(self, M, K0, K1, C=None, *, p_max=2.0, f_max_hz=None, first_only=False) -> Onsets:
        found = self._run(M, K0, K1, C, p_max, f_max_hz, first_only=first_only)
        return Onsets(found[:1] if first_only else found,
                      evaluations=max((o.evaluations for o in found), default=self.n_grid))

    def first(self, M, K0, K1, C=None, *, p_max=2.0, f_max_hz=None) -> Onset | None:
        found = self._run(M, K0, K1, C, p_max, f_max_hz, first_only=True)
        return found[0] if found else None


SOLVERS: dict[str, type] = {"tracking": Tracking, "dense": Dense}


def get(name: str = "tracking", **options) -> OnsetSolver:
    """The solver called ``name`` ("tracking" or "dense"), with its ``options`` (tracking:
    ``max_evals``; dense: ``n_grid``)."""
    try:
        kind = SOLVERS[name]
    except (KeyError, TypeError):
        raise InputError(f"solver: {name!r} is not a solver; allowed: "
                         + ", ".join(f'"{k}"' for k in SOLVERS)) from None
    return kind(**options)
