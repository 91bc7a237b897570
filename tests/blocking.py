"""A sitecustomize that makes modules unimportable, for tests of missing dependencies.

Written into a folder on a subprocess's PYTHONPATH, with ``SIMLIE_TEST_BLOCK`` naming the
top-level modules (comma-separated) whose import must fail as if not installed.
"""

SITECUSTOMIZE = """
import os, sys

BLOCKED = set(os.environ["SIMLIE_TEST_BLOCK"].split(","))


class Block:
    # Stands for a missing distribution: its import fails as if it were not installed.
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, Block())
"""
