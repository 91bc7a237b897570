"""The main job: run every derivation, confirm the generated code, print the report.

    python -m derivations            (make verify)

Exit status 0 when every derivation's checks hold and the generated code is up to date.
"""

from __future__ import annotations

import importlib
import sys
import time

from derivations import generate
from derivations.errata import MODULES, collect, noted


def main() -> int:
    start = time.perf_counter()
    checks = []
    print("simlie derivation report")
    print("=" * 72)
    for name in MODULES:
        t0 = time.perf_counter()
        module_checks = importlib.import_module(f"derivations.{name}").checks()
        checks += module_checks
        counted = [c for c in module_checks if c.status != "noted"]
        for c in counted:
            print(f"{c.status:9s} {c.key:32s} {c.title}")
        seconds = time.perf_counter() - t0
        print(f"{'':9s} ({name}: {len(counted)} checks, {seconds:.1f} s)")
    errata, slips = collect(checks), noted(checks)
    counts = {s: sum(c.status == s for c in checks) for s in ("verified", "derived", "erratum")}
    print("=" * 72)
    print(
        f"{counts['verified']} verified, {counts['derived']} derived, "
        f"{counts['erratum']} errata ({len(errata)} distinct)"
    )
    print(f"noted, not checks (slips of the text, read by eye): {len(slips)}")
    for n in slips:
        print(f"{'noted':9s} {n.key:32s} {n.location}")
    diff = generate.diff_against()
    if diff:
        sys.stdout.write(diff)
        print(f"generated code is STALE: run {generate.REGENERATE}")
        return 1
    print(f"generated code: up to date ({time.perf_counter() - start:.0f} s in all)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
