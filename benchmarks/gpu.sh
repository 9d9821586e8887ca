#!/usr/bin/env bash
# Run whenever a GPU is available: the CUDA tests, then the 3D benchmark at 10^5 and 10^6 grains
# (particle-steps per second, memory per grain, linearity). Record the figures in docs/model.md
# (Speed) with the GPU's name, which this prints first.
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
  python -m pytest -q -p no:cacheprovider tests/test_cuda_compile.py tests/test_cuda_run.py
else
  echo "device $device: the CUDA tests are skipped; the benchmark runs on it at small N"
fi
python benchmarks/dem_3d.py --device "$device" --grains "${grains[@]}" --repeats 1
