"""Symbolic derivations behind simlie.

Each module derives one result of the paper from its definition with SymPy and
checks it against what the paper prints.  A module exposes ``checks()``, which
performs the derivation and returns a list of :class:`derivations._report.Check`
records (``verified`` or ``erratum``).  ``python -m derivations`` runs them all
and prints the report; ``python -m derivations.generate`` writes the NumPy
kernels of ``src/simlie/_generated`` from the expressions derived here.
"""
