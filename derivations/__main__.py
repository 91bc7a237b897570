"""The main job: run every derivation, confirm the generated code, print the report.

    python -m derivations            (make verify)
    python -m derivations --fresh    (every derivation and the rendering computed anew)

Results come from :mod:`derivations._cache` when the sources and the pinned versions are
those they were computed from (the docs build and the test suite share them), otherwise
they are computed and stored; each module's line says which.

Exit status 0 when every derivation's checks hold and the generated code is up to date.
"""

from __future__ import annotations

import argparse
import sys
import time

from derivations import _cache, generate
from derivations.errata import MODULES, collect, noted


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--fresh", action="store_true", help="compute every result anew (and refresh the cache)"
    )
    args = parser.parse_args(argv)
    start = time.perf_counter()
    checks = []
    print("simlie derivation report")
    print("=" * 72)
    for name in MODULES:
        t0 = time.perf_counter()
        reused = not args.fresh and _cache.is_cached(f"checks-{name}")
        module_checks = _cache.module_checks(name, fresh=args.fresh)
        checks += module_checks
        counted = [c for c in module_checks if c.status != "noted"]
        for c in counted:
            print(f"{c.status:9s} {c.key:32s} {c.title}")
        how = "cached" if reused else f"{time.perf_counter() - t0:.1f} s"
        print(f"{'':9s} ({name}: {len(counted)} checks, {how})")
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
    generate.cached_render_all(fresh=args.fresh)
    diff = generate.diff_against(cached=True)
    if diff:
        sys.stdout.write(diff)
        print(f"generated code is STALE: run {generate.REGENERATE}")
        return 1
    print(f"generated code: up to date ({time.perf_counter() - start:.0f} s in all)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
