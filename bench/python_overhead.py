"""The Python API's overhead: plan + track + save through the module against
`calmride plan` + `calmride track` doing the same work (best of 5 each).

    PYTHONPATH=build/python python3 bench/python_overhead.py [SCENARIO]
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import calmride

ROOT = Path(__file__).resolve().parents[1]
scenario = sys.argv[1] if len(sys.argv) > 1 else "a12-exit"


def best(work, repeats=5):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return min(times)


with tempfile.TemporaryDirectory() as tmp:
    def cli():
        out = Path(tmp) / "cli"
        subprocess.run([str(ROOT / "build" / "calmride"), "-q", "plan", "--scenario", scenario, "--objective", "ms",
                        "--weight", "1", "--out", str(out)], check=True, stdout=subprocess.DEVNULL)
        subprocess.run([str(ROOT / "build" / "calmride"), "-q", "track", "--plan", str(out)], check=True, stdout=subprocess.DEVNULL)

    def python():
        result = calmride.track(calmride.plan(scenario, objective="ms", weight=1))
        result.save(Path(tmp) / "py")

    t_cli, t_py = best(cli), best(python)
print(f"{scenario}, MS, W 1: CLI plan + track {t_cli * 1000:.0f} ms, Python {t_py * 1000:.0f} ms, "
      f"ratio Python / CLI {t_py / t_cli:.3f} (goal <= 1.05)")
