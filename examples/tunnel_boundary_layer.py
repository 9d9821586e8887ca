"""A bed of 2 mm quartz in an oscillating water tunnel, the water column solved from the floor
through the bed to above the boundary layer: the bed shear stress it computes, as a Shields
number, beside Swart's friction-factor estimate, and how many surface grains left their pockets.

    python examples/tunnel_boundary_layer.py [--device cuda] [--short]
"""

import argparse
import tempfile
import warnings
from pathlib import Path

import numpy as np

from wavebed.analysis.runs import bed_shear_stress, bed_surface, surface_motion
from wavebed.bed import make_bed
from wavebed.config import set_value
from wavebed.output.netcdf import open_fluid, open_particles
from wavebed.presets import preset_case
from wavebed.run import run_case
from wavebed.build.forcing import swart_shields


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="0.2 s instead of one 5 s period")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    case = preset_case("tunnel")
    case.device = args.device
    case = set_value(case, "time.end_time", 0.2 if args.short else case.forcing.period)
    case = set_value(case, "output.formats", ["netcdf"])
    with tempfile.TemporaryDirectory() as folder:
        case.bed.file = str(Path(folder) / "bed.nc")
        make_bed(case)
        run_case(case, Path(folder) / "out")
        with open_particles(Path(folder) / "out") as ds, open_fluid(Path(folder) / "out") as fluid:
            ds, fluid = ds.load(), fluid.load()
    g = case.fluid
    tau = bed_shear_stress(fluid, bed_surface(ds), g.density, g.kinematic_viscosity)
    shields = np.abs(tau).max() / ((case.grains.density - g.density) * g.gravity * case.grains.diameter)
    share, count = surface_motion(ds, 0.0)
    print(f"after {float(ds.time.values[-1]):.2f} s: peak bed shear {np.abs(tau).max():.3f} Pa, Shields number {shields:.3f} "
          f"(Swart's f_w for the whole period: {swart_shields(case):.3f})")
    print(f"{share:.0%} of the {count} surface grains left their pockets")


if __name__ == "__main__":
    main()
