"""The paper's printed numbers, as data (SPEC §7).

Source: "On the Improved Method for the Mode Shapes of a Curved Beam in a Drum Brake" (OCR text
in ``../shared/paper/drum-brake-curved-beam-paper.md``), Table 1 and Table 2. The values are
copied as printed (two decimals in Table 1); nothing here is computed.

Notes on the numbers (why they are what they are):

- Table 1 is for the **symmetric** family. The paper does not state the shoe arc; its
  "numerical analysis" column is reproduced to every printed digit by eq. 15 at 132°
  (``TABLE1_ARC_DEG``), and those ten entries bound the arc to about 131.98°–132.02°.
- The caption says "eq. (7)"; the numbers are solutions of eq. (15).
- The Okamura et al. column is reproduced by the reconstruction of SPEC §2 in 9 of 10 entries;
  λ3(5) = 12.85 looks misprinted (the reconstruction gives 12.83 while λ1(5) and the other
  orders agree).
- Table 2 is for the coupled drum–shoe system; the paper gives no drum, shoe or lining data,
  so it is a comparison target only.
"""

from __future__ import annotations

from typing import NamedTuple

SOURCE = (
    'Table 1 and Table 2 of "On the Improved Method for the Mode Shapes of a Curved Beam in a '
    'Drum Brake" (shared/paper/drum-brake-curved-beam-paper.md)'
)

#: The shoe arc (degrees) at which eq. 15 reproduces Table 1's exact column (not printed).
TABLE1_ARC_DEG = 132.0
#: Table 1 is for this family.
TABLE1_FAMILY = "symmetric"
#: Decimals printed in Table 1.
TABLE1_DECIMALS = 2


class Table1Row(NamedTuple):
    """One printed row of Table 1: (λ1, λ3) by each method, as printed."""

    order: int
    exact: tuple[float, float]
    improved: tuple[float, float]
    okamura: tuple[float, float]


TABLE1 = (
    Table1Row(1, (2.18, 1.66), (2.15, 1.66), (1.89, 1.16)),
    Table1Row(2, (4.79, 4.58), (4.79, 4.58), (4.74, 4.43)),
    Table1Row(3, (7.51, 7.37), (7.51, 7.37), (7.49, 7.29)),
    Table1Row(4, (10.23, 10.13), (10.23, 10.13), (10.22, 10.07)),
    Table1Row(5, (12.96, 12.88), (12.96, 12.88), (12.95, 12.85)),
)

#: Printed entries believed to be misprints: (method, order, "lam1"|"lam3") -> note.
TABLE1_SUSPECT = {
    ("okamura", 5, "lam3"): "printed 12.85; the SPEC §2 reconstruction gives 12.83 "
    "(every other Okamura entry is reproduced) — probably a misprint",
}

#: Table 2: modal frequencies of the coupled system in Hz, modes 1–4.
TABLE2 = {
    "calculation": (938.83, 2645.75, 3088.47, 5070.56),
    "measurement": (945.35, 2648.80, 3244.0, 4394.5),
    "fem": (1001.7, 2783.0, 3438.2, 4756.0),
}

TABLE2_NOTE = (
    "Modes 1, 2, 4 follow the bare-ring ratios for S = 2, 3, 4 (1 : 2.828 : 5.423) within 0.4 %, "
    "so the paper's lining coupling was very weak; mode 3 is shoe-dominated. No drum, shoe or "
    "lining data are given."
)
