"""Benchmark: one wave period of the paper's case A (h = 5 cm, T = 2 s, H/L = 1/20), coupled
(fluid every step, as the paper, and every 10 steps) in the paper's in-bed mode and in the
water-column mode (the same waves as the column's forcing, mixing length), against the same run
with the fluid off. Prints wall time per period, µs per step and the coupled/grains-only ratio.

    python benchmarks/wave_period.py            # one full period, 2·10⁵ steps per variant
    python benchmarks/wave_period.py --short    # 2,000 steps per variant (best of 3)
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

from wavebed.bed import load_bed, make_bed, model_from_bed
from wavebed.build import coupled_model
from wavebed.config import buoyant_gravity
from wavebed.config import set_value
from wavebed.presets import preset_case


def timed(case, bed, steps: int, repeats: int) -> float:
    """The best of ``repeats`` timings of ``steps`` steps (this machine's timings vary run to run)."""
    best = float("inf")
    for _ in range(repeats):
        model = coupled_model(case, model_from_bed(case, bed, gravity=buoyant_gravity(case)), bed.surface_height)
        dt = case.time.dt
        model.compute_forces(dt)
        model.step(dt, 10)  # compile and warm up outside the timing
        start = time.perf_counter()
        model.step(dt, steps)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs per variant")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    case = preset_case("oda1995-a", steepness=1 / 20)
    case.device = args.device
    steps = 5000 if args.short else int(round(case.waves.period / case.time.dt))
    with tempfile.TemporaryDirectory() as folder:
        case.bed.file = str(Path(folder) / "bed.nc")
        make_bed(case)
        bed = load_bed(case.bed_path(), case)
        variants = [("grains only (fluid off)", set_value(case, "coupling.mode", "none"))]
        variants += [(f"in-bed, fluid every {n}", set_value(case, "coupling.fluid_every", n)) for n in (1, 10)]
        column = set_value(case, "coupling.fluid", "column")
        variants += [(f"column, fluid every {n}", set_value(column, "coupling.fluid_every", n)) for n in (1, 10)]
        baseline = None
        print(f"{'variant':28s} {'steps':>7s} {'wall [s]':>9s} {'us/step':>8s} {'ratio':>6s}")
        for label, variant in variants:
            variant.bed.file = case.bed.file
            seconds = timed(variant, bed, steps, args.repeats)
            baseline = baseline or seconds
            print(f"{label:28s} {steps:7d} {seconds:9.2f} {seconds / steps * 1e6:8.1f} {seconds / baseline:6.2f}")


if __name__ == "__main__":
    main()
