#!/usr/bin/env bash
# Every GPU measurement of a session, for the device machine (no network, Python 3.12 with JAX).
#   bash bench/gpu_session.sh STAGE...     stages: wgpu wgpu-tests cpu smoke envs train scaling
# Carried: .gl (Vulkan/EGL loader .debs), .bench (the mtlevy abi3 wheel, bench_wgpu binary,
# libvulkan.so.1; only the wheel once the wgpu stage is done), .benchmw (mujoco 3.3.0, glfw and
# pyopengl wheels for Meta-World's own envs), .gpu/gpu and one part .gpu/pK of the GPU wheels per call
# (bench/gpu_parts.sh makes three); the call that completes the set installs them. Calls, back to back:
#   1  carry .gl .bench .gpu/p1 .gpu/gpu                               bash bench/gpu_session.sh wgpu
#   2  carry .gpu/p2 .gpu/gpu                                          bash bench/gpu_session.sh
#   3  carry .gpu/p3 .gpu/gpu .gl .benchmw .bench/mtlevy-*.whl          ENVS_S=... bash bench/gpu_session.sh smoke envs
#   4  carry .gl .bench/mtlevy-*.whl                                   bash bench/gpu_session.sh train
# Results go to $OUT.
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
export PYTHONUNBUFFERED=1 XLA_PYTHON_CLIENT_PREALLOCATE=false NCCL_NVLS_ENABLE=0
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
[ -f $icd ] && export VK_DRIVER_FILES=$icd __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/gpu.txt"
[ -d /tmp/mt/mtlevy ] || python3 -m pip install -q --no-index --no-deps --target /tmp/mt .bench/mtlevy-*.whl
[ -d /tmp/mwsite/mujoco ] || [ ! -d .benchmw ] || python3 -m pip install -q --no-index --no-deps --target /tmp/mwsite .benchmw/*.whl
if [ -d .gpu/gpu ]; then eval "$(bash .gpu/gpu/install .gpu | tail -1)"; fi
# The wheel brings the compiled core; the Python package comes from this tree, so a fix between calls
# needs no new wheel (only a change to the Rust core does).
cp /tmp/mt/mtlevy/_core*.so py/mtlevy/
export PYTHONPATH=$PWD/py${PYTHONPATH:+:$PYTHONPATH}
# Meta-World's own envs need their pinned mujoco 3.3.0: an interpreter that sees it first.
printf '#!/bin/sh\nPYTHONPATH=/tmp/mwsite:%s MUJOCO_GL=egl exec python3 "$@"\n' "$PYTHONPATH" > /tmp/mwpy; chmod +x /tmp/mwpy
for stage in "$@"; do
  echo "=== $stage $(date +%T)"
  case $stage in
    wgpu) bash bench/gpu_host.sh 2>&1 | tee "$OUT/wgpu.md" ;;  # both backends compared at every step
    wgpu-tests) MTLEVY_WGPU_ADAPTER=nvidia timeout 150 python3 -m pytest -q -p no:cacheprovider tests/test_wgpu.py 2>&1 | tail -8 | tee "$OUT/pytest_wgpu.txt" ;;
    cpu) python3 bench/bench_decide.py --max-envs 16000000 --threads 1 16 2>&1 | tee "$OUT/cpu.md" ;;
    smoke) timeout 300 python3 tools/gpu_smoke.py --steps 20 2>&1 | tee "$OUT/smoke.txt" ;;
    envs) s=${ENVS_S:-540}  # the whole env benchmark's seconds: half for the MT10 sweep
          timeout $s python3 bench/bench_envs.py --device cuda --mw-python /tmp/mwpy --out "$OUT/envs.json" \
            --budget-s $((s / 2)) --total-s $((s - 20)) ${ENVS_SIZES:+--sizes $ENVS_SIZES} 2>&1 | tee "$OUT/envs.md" ;;
    scaling) timeout ${SCALING_S:-540} python3 bench/bench_scaling.py --device cuda --json "$OUT/scaling.json" 2>&1 | tee "$OUT/scaling.md" ;;
    train) timeout ${TRAIN_S:-480} python3 bench/bench_train.py --device cuda --steps 200 --json "$OUT/train.json" 2>&1 | tee "$OUT/train.md" ;;
  esac
done
