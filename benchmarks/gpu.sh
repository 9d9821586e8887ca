#!/usr/bin/env bash
# Run whenever a GPU is available: the CUDA tests, then the 3D benchmark at 10^5 and 10^6 grains
# (particle-steps per second, memory per grain, linearity), on one rank and, where the machine has
# several GPUs, decomposed one rank per GPU. Record the figures in docs/model.md (Speed) and
# docs/parallel.md with the GPUs' names, which this prints first.
#
#   bash benchmarks/gpu.sh                              # on a GPU machine
#   bash benchmarks/gpu.sh --device cpu --grains 2000   # what the test suite runs, so it cannot rot
set -euo pipefail
cd "$(dirname "$0")/.."
device=cuda
grains=(1e5 1e6)
while [[ $# -gt 0 ]]; do
  case "$1" in
    --device) device="$2"; shift 2 ;;
    --grains) shift; grains=(); while [[ $# -gt 0 && "$1" != --* ]]; do grains+=("$1"); shift; done ;;
    *) echo "gpu.sh: unknown option $1 (allowed: --device DEVICE, --grains N ...)" >&2; exit 2 ;;
  esac
done
python -c "import warp as wp; wp.init(); print('devices:', ', '.join(f'{d} ({d.name})' for d in wp.get_devices()))"
if [[ "$device" == cuda* ]]; then
  python -m pytest -q -p no:cacheprovider tests/unit/test_cuda_compile.py tests/unit/test_cuda_run.py
else
  echo "device $device: the CUDA tests are skipped; the benchmark runs on it at small N"
fi
gpus=$(python -c "import warp as wp; wp.init(); print(wp.get_cuda_device_count() if wp.is_cuda_available() else 0)" | tail -1)
ranks=(1)
if [[ "$device" == cuda* && "$gpus" -gt 1 ]]; then ranks=(1 "$gpus"); fi
python benchmarks/dem_3d.py --device "$device" --grains "${grains[@]}" --repeats 1 --ranks "${ranks[@]}"
