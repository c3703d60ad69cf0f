"""brakegen — drum-brake squeal analysis from closed-form, SymPy-derived kernels.

The model (``../shared/SPEC.md``): an inextensible ring (drum) coupled through a Winkler
lining with Coulomb friction to two free-free curved beams (shoes). Binary flutter — two
modes merging as the friction coefficient grows — is squeal.

Stages (DESIGN.md): ``derivations/`` derive the matrix entries in closed form with SymPy;
``brakegen.codegen`` lowers them (joint CSE), emits them through ``templates/`` and writes
``generated/``; this package is the *run* stage and imports no SymPy on its numeric path.

Modules of the run stage:

- ``brakegen.shoe``       curved free-free beam: characteristic values, mode shapes
- ``brakegen.drum``       inextensible ring: bare-ring frequencies
- ``brakegen.params``     TOML parameter files, the embedded reference brake, validation
- ``brakegen.kernels``    the generated kernels (NumPy or compiled C backend)
- ``brakegen.assembly``   M, K, A, B per drum order from parameters
- ``brakegen.stability``  complex modes, flutter onset, batched growth rates
- ``brakegen.cli``        the ``brakegen`` command line (one module per command in ``commands/``)

Units are SI throughout; angles are radians in the Python API and degrees in parameter files
and on the command line.
"""

__version__ = "0.1.0"
