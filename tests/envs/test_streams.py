"""Every MT10 scene's CUDA stream gets a hardware work queue of its own: CUDA gives a process 8 by
default (CUDA_DEVICE_MAX_CONNECTIONS), fewer than the ten scenes' streams plus JAX's, and streams that
share a queue run one after the other. Importing mtlevy raises it to 32, CUDA's most, unless the user
set it."""

from __future__ import annotations

import os
import subprocess
import sys

CODE = "import os, mtlevy; print(os.environ['CUDA_DEVICE_MAX_CONNECTIONS'])"


def connections(**env) -> str:
    e = {k: v for k, v in os.environ.items() if k != "CUDA_DEVICE_MAX_CONNECTIONS"} | env
    r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, env=e, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_importing_mtlevy_gives_each_scene_stream_its_own_work_queue():
    assert connections() == "32"


def test_a_users_own_setting_is_kept():
    assert connections(CUDA_DEVICE_MAX_CONNECTIONS="1") == "1"
