"""Whether a change to the training code keeps a job's results bit for bit: runs a set of small jobs
through the CLI (as a user runs them) with the sources of one tree, then compares two such result
folders array by array.

    PYTHONPATH=OLD/py python tools/bit_identity.py run /tmp/before    # with the code before the change
    PYTHONPATH=NEW/py python tools/bit_identity.py run /tmp/after     # with the code after it
    python tools/bit_identity.py compare /tmp/before /tmp/after       # exit status 1 on any difference

The jobs: a toy-env job (two methods x two seeds, observations normalised, 2-step targets) run
whole; the same job killed after its first checkpoint's interval and resumed (``--steps`` first
shortened, then raised with ``--resume``: save, restore and the logs' continuation); and a short MT10
job (1 env per task, small networks). ``compare`` checks every array of every ``checkpoint.npz``
with ``np.array_equal``, the checkpoint metadata but its wall time and output folder, every row of every
``metrics.csv`` and ``eval.csv`` but their wall-time columns, and ``summary.txt`` but its wall time.
"""

from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

TOY = ["--env", "toy", "--toy-tasks", "3", "--envs-per-task", "2", "--horizon", "10", "--hidden", "16", "16"]
TOY += ["--method", "mt-levy", "qmp", "--seeds", "0", "1", "--batch-size", "24", "--warmup-steps", "20"]
TOY += ["--obs-norm", "shared", "--n-step", "2", "--eval-every", "300", "--eval-episodes", "2"]
TOY += ["--log-every", "60", "--checkpoint-every", "300", "--no-progress", "--no-plot"]
MT10 = ["--env", "mt10", "--envs-per-task", "1", "--horizon", "50", "--hidden", "32", "32"]
MT10 += ["--method", "mt-levy", "ez-greedy", "--seeds", "0", "--batch-size", "40", "--warmup-steps", "50"]
MT10 += ["--steps", "2000", "--eval-every", "1000", "--eval-episodes", "1", "--log-every", "500"]
MT10 += ["--checkpoint-every", "1000", "--no-progress", "--no-plot"]
WALL = {"time", "env_steps_per_s", "updates_per_s"}  # columns that measure wall time


def mtlevy(*args: str) -> None:
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    r = subprocess.run([sys.executable, "-m", "mtlevy.cli", "train", *args], env=env, capture_output=True,
                       text=True)  # fmt: skip
    if r.returncode:
        raise SystemExit(f"mtlevy train {' '.join(args)} failed:\n{r.stderr}")


def run(out: Path) -> None:
    mtlevy(*TOY, "--steps", "1200", "--out", str(out / "toy"))
    mtlevy(*TOY, "--steps", "600", "--out", str(out / "toy-resumed"))
    mtlevy("--out", str(out / "toy-resumed"), "--resume", "--steps", "1200")
    mtlevy(*MT10, "--out", str(out / "mt10"))


def csv_rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in WALL} for r in csv.DictReader(f)]


def differences(a: Path, b: Path) -> list[str]:
    """What differs between the result folders ``a`` and ``b`` (empty: bit-identical)."""
    found, checked = [], 0
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.suffix in (".npz", ".csv", ".txt"))
    if files != sorted(p.relative_to(b) for p in b.rglob("*") if p.suffix in (".npz", ".csv", ".txt")):
        found.append("the folders hold different files")
    for rel in files:
        x, y = a / rel, b / rel
        if not y.exists():
            continue
        if rel.suffix == ".npz":
            with np.load(x, allow_pickle=False) as zx, np.load(y, allow_pickle=False) as zy:
                if set(zx.files) != set(zy.files):
                    found.append(f"{rel}: keys differ: {sorted(set(zx.files) ^ set(zy.files))}")
                for k in sorted(set(zx.files) & set(zy.files)):
                    if k == "__meta__":
                        mx, my = (json.loads(str(z[k])) for z in (zx, zy))
                        for m in (mx, my):  # wall time, and the folder the job was written to
                            m.pop("elapsed", None), m["config"].pop("out", None)
                        same = mx == my
                    else:
                        x_, y_ = zx[k], zy[k]
                        nan = x_.dtype.kind in "fc"  # NaN where nothing was measured counts as equal
                        same = x_.dtype == y_.dtype and np.array_equal(x_, y_, equal_nan=nan)
                    checked += 1
                    if not same:
                        found.append(f"{rel}: {k} differs")
        elif rel.suffix == ".csv":
            checked += 1
            if csv_rows(x) != csv_rows(y):
                found.append(f"{rel}: rows differ")
        else:
            checked += 1
            wall = re.compile(r"wall time: \d+ s")
            if wall.sub("", x.read_text()) != wall.sub("", y.read_text()):
                found.append(f"{rel}: differs")
    print(f"compared {checked} arrays and files in {len(files)} files")
    return found


def main() -> int:
    what, *paths = sys.argv[1:]
    if what == "run":
        run(Path(paths[0]))
        return 0
    found = differences(Path(paths[0]), Path(paths[1]))
    print("\n".join(found) if found else "bit-identical")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
