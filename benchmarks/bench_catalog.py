"""Clean / unclean counts of the malformed-input catalog against a deixis source tree.

Each case runs in its own process (4 GB address-space limit, 60 s timeout) with the given
``src`` first on the path, and is clean when it passes the catalog's checks (exit code, a
one-line message naming the expected thing, no traceback, input files unchanged). Pointing it at
an older checkout gives the "before" count of a hardening change.

Run: python benchmarks/bench_catalog.py [SRC] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = r'''
import contextlib, io, resource, sys
resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
sys.path.insert(0, sys.argv[3])
from pathlib import Path
import tests.test_malformed_catalog as T
name, d = sys.argv[1], Path(sys.argv[2])
case = next(c for c in T.CATALOG if c[0] == name)
from deixis.cli import main
err = io.StringIO()
try:
    args = case[1](d)
    before = T._hashes(d)
    with contextlib.redirect_stderr(err):
        rc = main(args)
    T._check(name, rc, case[3], err.getvalue(), case[2], before, d)
    print("CLEAN")
except BaseException as e:  # noqa: BLE001 - every escape is an unclean case
    print("UNCLEAN", type(e).__name__, str(e)[:200].replace("\n", " "))
'''


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", nargs="?", default=str(ROOT / "src"), help="the deixis source tree to test")
    ap.add_argument("--json", type=Path, default=None, help="write every case's outcome here")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from tests.test_malformed_catalog import CATALOG

    out: dict[str, str] = {}
    for name, *_ in CATALOG:
        d = tempfile.mkdtemp()
        try:
            r = subprocess.run([sys.executable, "-c", CASE, name, d, str(ROOT)], capture_output=True, text=True,
                               timeout=60, env={**os.environ, "PYTHONPATH": args.src})
            out[name] = (r.stdout.strip().splitlines() or ["UNCLEAN no output"])[-1]
        except subprocess.TimeoutExpired:
            out[name] = "UNCLEAN timeout (60 s)"
        finally:
            shutil.rmtree(d, ignore_errors=True)
    clean = sum(v == "CLEAN" for v in out.values())
    escaped = sum(v.split()[1] not in ("AssertionError", "timeout") for v in out.values() if v != "CLEAN")
    print(f"{clean} clean, {len(out) - clean} unclean of {len(out)} cases "
          f"({escaped} with an exception escaping main(), a traceback in the console)")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
