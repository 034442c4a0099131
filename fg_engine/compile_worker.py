"""A worker of fg_engine.precompile: compiles the kernels it is sent into numba's on-disk cache.

Reads one pickle from stdin, {"path": sys.path of the parent, "items": [(module, attribute,
argument types)]}, imports each module and compiles each kernel for its argument types (the
dispatcher writes the result into the cache the parent then loads). A kernel that fails to
compile is reported on stderr and left for the parent.
"""
from __future__ import annotations

import importlib
import pickle
import sys
import traceback


def main() -> int:
    job = pickle.loads(sys.stdin.buffer.read())
    sys.path[:] = job["path"]
    failed = 0
    for module, attribute, signature in job["items"]:
        try:
            getattr(importlib.import_module(module), attribute).compile(signature)
        except Exception:                       # noqa: BLE001 (the parent compiles it instead)
            traceback.print_exc()
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
