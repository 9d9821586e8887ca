"""Waves over a bed: the paper's case A at H/L = 1/20 for a fraction of a period, coupled grains
and fluid, then the regime and how far the surface grain travelled.

    python examples/wave_over_bed.py [--device cuda] [--short]
"""

import argparse
import tempfile
import warnings
from pathlib import Path

from wavebed.analysis.runs import summarize, trajectory
from wavebed.bed import make_bed
from wavebed.config import set_value
from wavebed.output.netcdf import open_particles
from wavebed.presets import preset_case
from wavebed.run import run_case


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="a 4 cm domain and 0.1 s")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")  # H/L = 1/20 at 5 cm depth is past breaking, as in the paper
    case = preset_case("oda1995-a", steepness=1 / 20)
    case.device = args.device
    if args.short:
        case = set_value(set_value(case, "domain.length", 0.04), "coupling.fluid_every", 10)
    case = set_value(case, "time.end_time", 0.1 if args.short else 0.5)
    with tempfile.TemporaryDirectory() as folder:
        case.bed.file = str(Path(folder) / "bed.nc")
        make_bed(case)
        run_case(case, Path(folder) / "out")
        with open_particles(Path(folder) / "out") as ds:
            ds = ds.load()
    summary = summarize(ds)
    _, eta_x, eta_z = trajectory(ds)
    print(f"after {float(ds.time.values[-1]):.2f} s: {summary.regime}, moving layer {summary.moving_layer_d:.1f} d, "
          f"{summary.moved_fraction:.0%} of the grains moved 0.5 d or more")
    print(f"the surface grain nearest mid-domain moved {eta_x[-1] * 1e3:+.2f} mm along the wave, {eta_z[-1] * 1e3:+.2f} mm up")


if __name__ == "__main__":
    main()
