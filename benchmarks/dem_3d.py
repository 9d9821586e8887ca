"""Benchmark: a 3D bed of grains (periodic in x and y, no fluid) stepping under gravity, wavebed
against LAMMPS (``gran/hooke/history``, the same constants, dt, skin, drag, frozen roughness and
bottom wall) on 1 and 2 MPI ranks. Prints particle-steps per second, wavebed's memory per grain
and how its cost grows with the number of grains, each figure the best of ``--repeats`` runs.

    python benchmarks/dem_3d.py                          # 10^4 and 10^5 grains, and LAMMPS
    python benchmarks/dem_3d.py --grains 1e4 1e5 1e6     # the cost from 10^4 to 10^6 (is it linear?)
    python benchmarks/dem_3d.py --device cuda --grains 1e5 1e6
    python benchmarks/dem_3d.py --short                  # a quick check that it runs
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from wavebed.bed import initial_grains
from wavebed.build import granular_model
from wavebed.config import buoyant_gravity
from wavebed.config import case_from_dict

sys.path.insert(0, str(Path(__file__).parent / "peers"))
from lammps_granular import find_lammps, run_lammps  # noqa: E402


def bed_case(grains: int, device: str):
    """A square 3D bed of about ``grains`` 2 mm grains, 10 layers deep, over a glued layer."""
    side = math.sqrt(grains / 10.0) * 2.0e-3
    levels = grains / (0.8 * int(side / 2.6e-3) ** 2)
    height = 2.0e-3 + (levels + 2) * 2.6e-3
    return case_from_dict({
        "device": device, "domain": {"length": side, "width": side, "height": height},
        "grains": {"count": int(grains)}, "coupling": {"mode": "none"},
    }, "benchmark")


def memory_per_grain(model) -> float:
    """Bytes of device arrays held by the grain model, per grain: its own arrays and those it keeps
    in tuples (the spare neighbour list the next rebuild writes into)."""
    import warp as wp

    def arrays(value):
        if isinstance(value, wp.array):
            yield value
        elif isinstance(value, (tuple, list)):
            for item in value:
                yield from arrays(item)

    total = sum(array.capacity for value in vars(model).values() for array in arrays(value))
    return total / model.count


def run_wavebed(case, steps: int) -> tuple[float, object]:
    particles = initial_grains(case)
    model = granular_model(case, particles, gravity=buoyant_gravity(case), background_damping=case.bed.settling_damping)
    dt = case.time.dt
    model.compute_forces(dt)
    model.step(dt, 10)  # compile and warm up outside the timing
    start = time.perf_counter()
    model.step(dt, steps)
    if case.device != "cpu":
        import warp as wp

        wp.synchronize_device(case.device)
    return time.perf_counter() - start, model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--grains", type=float, nargs="+", default=[1e4, 1e5])
    parser.add_argument("--steps", type=int, default=None, help="steps per run (default: 10^7 particle-steps, at least 100)")
    parser.add_argument("--short", action="store_true", help="2000 grains, 200 steps")
    parser.add_argument("--repeats", type=int, default=2, help="runs of each code; the fastest counts")
    parser.add_argument("--lammps", default=find_lammps(), help="LAMMPS executable (Debian: apt-get install lammps)")
    args = parser.parse_args()
    sizes = [2000] if args.short else [int(n) for n in args.grains]
    print(f"{'grains':>8s} {'steps':>6s} {'wavebed [p-steps/s]':>20s} {'bytes/grain':>11s} {'LAMMPS 1 rank':>14s} {'2 ranks':>10s} {'ratio (1 rank)':>15s}")
    first = None
    for size in sizes:
        case = bed_case(size, args.device)
        steps = 200 if args.short else (args.steps or max(100, int(1e7 / size)))
        ours, theirs = 0.0, {1: 0.0, 2: 0.0}
        for _ in range(args.repeats):
            seconds, model = run_wavebed(case, steps)
            ours = max(ours, model.count * steps / seconds)
            if args.lammps and args.device == "cpu":
                particles = initial_grains(case)
                for ranks in (1, 2):
                    lammps_seconds, atoms = run_lammps(case, particles, steps, args.lammps, ranks=ranks)
                    theirs[ranks] = max(theirs[ranks], atoms * steps / lammps_seconds)
        first = first or (model.count, ours)
        peer = f"{theirs[1]:14.3e} {theirs[2]:10.3e} {ours / theirs[1]:15.2f}" if theirs[1] else f"{'(no lmp)':>14s} {'':>10s} {'':>15s}"
        print(f"{model.count:8d} {steps:6d} {ours:20.3e} {memory_per_grain(model):11.0f} {peer}")
    if len(sizes) > 1:
        print(f"cost per particle-step from {first[0]} grains to {model.count}: ratio {first[1] / ours:.2f} (1.00 is linear)")


if __name__ == "__main__":
    np.seterr(all="raise")
    main()
