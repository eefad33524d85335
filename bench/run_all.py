"""Run every benchmark of the stack, one after the other, and say which met its target.

    .venv/bin/python bench/run_all.py

Each bench_*.py prints its own figures and the ratio against a reference measured in the same
run, and exits non-zero when it misses its target.
"""

import subprocess
import sys
from pathlib import Path


def main() -> int:
    here = Path(__file__).resolve().parent
    results = []
    for script in sorted(here.glob("bench_*.py")):
        print(f"== {script.name}", flush=True)
        code = subprocess.run([sys.executable, str(script)], cwd=here.parent,
                              check=False).returncode
        results.append((script.name, code))
    print("== summary")
    for name, code in results:
        print(f"{'PASS' if code == 0 else 'FAIL'}  {name}")
    return 0 if all(code == 0 for _, code in results) else 1


if __name__ == "__main__":
    sys.exit(main())
