"""Benchmark: settling a bed with wavebed (Warp, CPU) and with LAMMPS on one core, same problem.

Both codes start from the same grains (wavebed's random placement), use the same linear
spring–dashpot with Coulomb friction and tangential history (LAMMPS ``gran/hooke/history``), the
same constants, dt, skin, buoyant gravity and settling drag, fixed hemispheres as frozen atoms
and a bottom wall; LAMMPS is 2D (``enforce2d``; its y is our z). Prints particle-steps per second
of both and their ratio, each the best of ``--repeats`` alternating runs (this machine's timings
vary by up to 2x from run to run). Speed targets live here, never in the tests.

    python benchmarks/settle_vs_lammps.py            # the paper's bed and a 20,000-grain bed
    python benchmarks/settle_vs_lammps.py --short    # a quick check that it runs
"""

from __future__ import annotations

import argparse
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


def problems(short: bool):
    if short:
        return [("paper bed, short", {"domain": {"length": 0.2}, "grains": {"layers": 6}}, 2000)]
    return [
        ("paper bed (600 grains)", {"domain": {"length": 0.2}, "grains": {"layers": 6}}, 30000),
        ("20,000-grain bed", {"domain": {"length": 1.0, "height": 0.3}, "grains": {"count": 20000}}, 5000),
    ]


def run_wavebed(case, steps: int, device: str) -> tuple[float, int]:
    particles = initial_grains(case)
    model = granular_model(case, particles, gravity=buoyant_gravity(case), background_damping=case.bed.settling_damping)
    dt = case.time.dt
    model.compute_forces(dt)
    model.step(dt, 10)  # compile and warm up outside the timing
    start = time.perf_counter()
    model.step(dt, steps)
    if device != "cpu":
        import warp as wp

        wp.synchronize_device(device)
    return time.perf_counter() - start, model.count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="a small problem, to check the script runs")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each code; the fastest counts")
    parser.add_argument("--lammps", default=find_lammps(), help="LAMMPS executable (Debian: apt-get install lammps)")
    args = parser.parse_args()
    print(f"{'problem':26s} {'grains':>7s} {'steps':>6s} {'wavebed [p-steps/s]':>20s} {'LAMMPS 1 core':>14s} {'ratio':>6s}")
    for label, sections, steps in problems(args.short):
        case = case_from_dict({**sections, "device": args.device})
        ours, theirs = 0.0, 0.0
        for _ in range(args.repeats):
            seconds, count = run_wavebed(case, steps, args.device)
            ours = max(ours, count * steps / seconds)
            if args.lammps:
                lammps_seconds, atoms = run_lammps(case, initial_grains(case), steps, args.lammps)
                theirs = max(theirs, atoms * steps / lammps_seconds)
        if args.lammps:
            print(f"{label:26s} {count:7d} {steps:6d} {ours:20.3e} {theirs:14.3e} {ours / theirs:6.2f}")
        else:
            print(f"{label:26s} {count:7d} {steps:6d} {ours:20.3e} {'(no lmp)':>14s}")


if __name__ == "__main__":
    np.seterr(all="raise")
    main()
