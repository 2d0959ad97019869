"""mtlevy: MT-Lévy exploration for multi-task RL on Meta-World MT10.

Public API:
- :class:`Explorer`, :class:`Decision`: batched MT-Lévy decisions (Rust core, ``mtlevy._core``).
- :func:`wgpu_adapters`: the Vulkan adapters that ``backend="wgpu"`` can run on.
- :mod:`mtlevy.tasks`: MT10 task names and task embeddings.
- :mod:`mtlevy.envs`: MT10 (Meta-World v3) batched on MuJoCo Warp.
- :mod:`mtlevy.train`: multi-head SAC with MT-Lévy, the baselines and the ablations (``mtlevy train``).
"""

import os as _os
import tempfile as _tempfile

# Mesa's Vulkan driver (wgpu on lavapipe) warns on every start without one.
_os.environ.setdefault("XDG_RUNTIME_DIR", _tempfile.gettempdir())
# CUDA gives a process 8 hardware work queues by default; the ten MT10 scenes' streams and JAX's share
# them, and two streams on one queue run one after the other. 32 (the most) lets every stream run
# concurrently. Read when the CUDA context is made: import mtlevy before JAX or Warp start the GPU.
_os.environ.setdefault("CUDA_DEVICE_MAX_CONNECTIONS", "32")

from mtlevy._core import __version__  # noqa: E402
from mtlevy.explorer import Decision, Explorer, wgpu_adapters  # noqa: E402

__all__ = ["Decision", "Explorer", "__version__", "wgpu_adapters"]

# Heavy subpackages (MuJoCo Warp, JAX) load on first use: `mtlevy.envs.MT10(...)` works after
# `import mtlevy` without making the explorer pay for them.
_LAZY = ("envs", "tasks", "train", "agents", "analysis")


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return importlib.import_module(f"mtlevy.{name}")
    raise AttributeError(f"module 'mtlevy' has no attribute {name!r}")
