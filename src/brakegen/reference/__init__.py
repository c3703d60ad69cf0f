"""Independent references: models written from SPEC.md alone, sharing no code with the Ritz model.

``fe`` — an in-plane finite-element model of the drum brake (curved-beam elements for the drum
ring and the two shoes, Winkler lining, Coulomb friction), the yardstick for the Ritz model.
``fe_elements`` — its curved-beam element.
"""
