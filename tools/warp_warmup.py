"""Compile MuJoCo Warp's CUDA kernels for every MT10 scene at once, one process per task, so a fresh
GPU host fills Warp's kernel cache in the time of the slowest scene rather than of all ten in a row
(the first compile otherwise takes minutes; every later process loads the cache).

    python tools/warp_warmup.py [--device cuda]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

CHILD = """
import os, sys, time, numpy as np
from mtlevy.envs import MT10
t = time.perf_counter()
env = MT10(envs_per_task={{{task!r}: 1}}, device={device!r})
env.reset()
env.step(np.zeros((1, 4), np.float32))  # compiles, then captures the step
env.step(np.zeros((1, 4), np.float32))
print(f"{task:24s} {{time.perf_counter() - t:6.1f}} s  {{env.step_mode}}", flush=True)
os._exit(0)  # the cache is written; skip teardown, where a native thread aborted 4 of 10 children on an H200
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--device", default="cuda")
    args = ap.parse_args()
    from mtlevy.envs import MT10_TASKS

    t0 = time.perf_counter()
    procs = [
        subprocess.Popen([sys.executable, "-c", CHILD.format(task=t, device=args.device)]) for t in MT10_TASKS
    ]
    codes = [p.wait() for p in procs]
    print(f"all scenes compiled in {time.perf_counter() - t0:.1f} s; exit codes {codes}", flush=True)
    return max(codes)


if __name__ == "__main__":
    sys.exit(main())
