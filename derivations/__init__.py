"""Symbolic derivations behind simlie.

Each module derives one result of the paper from its definition with SymPy and
checks it against what the paper prints.  A module exposes ``checks()``, which
performs the derivation and returns a list of :class:`derivations._report.Check`
records (``verified`` or ``erratum``).  ``python -m derivations`` runs them all
and prints the report; ``python -m derivations.generate`` writes the NumPy
kernels of ``src/simlie/_generated`` from the expressions derived here.
"""

from pathlib import Path

#: The folder that holds ``derivations/``: a source checkout's root, or the
#: ``site-packages`` of an installation (``pip install 'simlie[derive]'``).
ROOT = Path(__file__).resolve().parent.parent
#: Whether :data:`ROOT` is a source checkout (simlie in ``src/``), not an installation.
CHECKOUT = (ROOT / "src" / "simlie").is_dir()
#: The simlie sources the derivations generate into and evaluate: ``src/simlie`` in a
#: checkout; installed, the package beside ``derivations/`` (the wheel puts both there).
SIMLIE_DIR = ROOT / "src" / "simlie" if CHECKOUT else ROOT / "simlie"
