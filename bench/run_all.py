"""Run every benchmark script in bench/ (``bench_*.py``), one after the other.

They run in sequence, never side by side, because each one times itself against baselines
in the same run (the machine has 2 cores).  Each script's output is passed through; a
summary with each script's wall time and exit status ends the run.  Arguments after ``--``
go to every script (e.g. ``-- --repeat 5``).  Exit status 1 if any script failed.

    python bench/run_all.py [--only NAME ...] [-- ARGS...]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def scripts() -> list[Path]:
    return sorted(p for p in HERE.glob("bench_*.py") if p.is_file())


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    passthrough: list[str] = []
    if "--" in argv:
        k = argv.index("--")
        argv, passthrough = argv[:k], argv[k + 1:]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", metavar="NAME",
                    help="run only these scripts (e.g. bench_speed or bench_speed.py)")
    args = ap.parse_args(argv)
    todo = scripts()
    if args.only:
        wanted = {n if n.endswith(".py") else n + ".py" for n in args.only}
        unknown = wanted - {p.name for p in todo}
        if unknown:
            print(f"error: no benchmark {', '.join(sorted(unknown))} in {HERE}", file=sys.stderr)
            return 2
        todo = [p for p in todo if p.name in wanted]
    results = []
    for path in todo:
        print(f"\n===== {path.name} " + "=" * max(0, 60 - len(path.name)), flush=True)
        t0 = time.perf_counter()
        code = subprocess.call([sys.executable, str(path), *passthrough], cwd=HERE.parent)
        results.append((path.name, code, time.perf_counter() - t0))
    print("\n===== summary " + "=" * 50)
    for name, code, dt in results:
        print(f"{name:28s} {'ok' if code == 0 else f'FAILED (exit {code})':18s} {dt:7.1f} s")
    return 0 if all(code == 0 for _, code, _ in results) else 1


if __name__ == "__main__":
    sys.exit(main())
