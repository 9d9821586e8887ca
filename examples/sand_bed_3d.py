"""A 3D bed of real sand in an oscillating water tunnel: a lognormal grain-size distribution
(d50 = 2 mm, σ_g = 1.2), rolling resistance for the grains' shape (the elastic–plastic spring,
which holds a resting bed still), periodic in x and y over a disordered floor, the water column.
Prints the bed's packing and sizes, then what moved.

    python examples/sand_bed_3d.py [--device cuda] [--short]
"""

import argparse
import tempfile
import warnings
from pathlib import Path

from wavebed.analysis.runs import summarize
from wavebed.bed import bed_surface_height, make_bed, solid_fraction
from wavebed.config import set_value
from wavebed.output.netcdf import open_particles
from wavebed.physics.sizes import mass_percentiles
from wavebed.presets import preset_case
from wavebed.run import run_case


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="4 layers for 0.05 s instead of 6 for half a period")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    case = preset_case("tunnel-3d")
    for key, value in {
        "device": args.device,
        "grains.distribution": "lognormal", "grains.geometric_std": 1.2, "domain.height": 0.15, "domain.width": 0.02,
        "grains.layers": 6, "forcing.velocity_amplitude": 1.5,
        "contact.rolling_friction": 0.1, "contact.rolling": "epsd",
        "time.end_time": 0.05 if args.short else 2.5,
        "output.formats": ["netcdf"],
        **({"grains.layers": 4} if args.short else {}),
    }.items():
        if key == "grains.distribution":
            case = set_value(set_value(case, "grains.polydispersity", 0.0), key, value)
        else:
            case = set_value(case, key, value)
    with tempfile.TemporaryDirectory() as folder:
        case.bed.file = str(Path(folder) / "bed.nc")
        _, settled = make_bed(case)
        m, d = settled.model, case.grains.diameter
        surface = bed_surface_height(m.positions(), m.diameter, m.mobile, case.domain.length, case.domain.width)
        phi = solid_fraction(m.positions(), m.diameter, m.mobile, case.domain.length, 1.5 * d, surface - 1.5 * d, case.domain.width)
        d10, d50, d90 = mass_percentiles(m.diameter[m.mobile])
        print(f"{int(m.mobile.sum())} grains, d10/d50/d90 = {d10 * 1e3:.2f}/{d50 * 1e3:.2f}/{d90 * 1e3:.2f} mm by mass, "
              f"surface {surface / d:.1f} d50, solid volume fraction {phi:.3f}")
        run_case(case, Path(folder) / "out")
        with open_particles(Path(folder) / "out") as ds:
            summary = summarize(ds.load())
    moved = f"d50 of what moved {summary.moved_d50 * 1e3:.2f} mm" if summary.moved_fraction > 0 else "nothing moved 0.5 d"
    print(f"after {case.time.end_time:g} s: {summary.regime}; {summary.surface_moved_fraction:.0%} of the surface grains "
          f"left their pockets; {moved}")


if __name__ == "__main__":
    main()
