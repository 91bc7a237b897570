"""``python -m simlie``: the command line (:mod:`simlie.cli`)."""

from simlie.cli import main

raise SystemExit(main())
