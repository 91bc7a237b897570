"""The code generator: kernels built by the derivations, printed for each target.

* :mod:`~derivations.codegen.ir`: the target-neutral kernel IR (``Kernel``, ``Branch``,
  steps, the IR functions ``hypot`` and ``quotient``);
* :mod:`~derivations.codegen.registry`: what is generated, as typed objects (the NumPy
  modules, the C target's kernel lists);
* :mod:`~derivations.codegen.backends`: one printer per target (``numpy``, ``c``);
* :mod:`~derivations.codegen.format`: the header and the pinned formatter;
* :mod:`~derivations.codegen.files`: rendering, writing and diffing the generated files;
* :mod:`~derivations.codegen.cli`: ``python -m derivations.generate`` (``--check``).

Imports go one way: ``cli -> files -> registry -> derivation modules -> ir`` and
``files -> backends -> ir, format``.
"""
