"""Settle the paper's bed and print what it looks like: surface height, packing, contacts.

    python examples/settle_bed.py [--device cuda] [--short]
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

from wavebed.bed import bed_surface_height, make_bed, solid_fraction
from wavebed.presets import preset_case


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="a 2 cm wide bed, for a quick check")
    args = parser.parse_args(argv)
    case = preset_case("oda1995-a")
    case.device = args.device
    if args.short:
        case.domain.length = 0.02
        case.bed.kinetic_energy_tolerance = 1e-6
    with tempfile.TemporaryDirectory() as folder:
        path, result = make_bed(case, Path(folder) / "bed.nc")
    model = result.model
    x, d = model.positions(), case.grains.diameter
    surface = bed_surface_height(x, model.diameter, model.mobile, model.box.length_x)
    phi = solid_fraction(x, model.diameter, model.mobile, model.box.length_x, 1.5 * d, surface - 1.5 * d)
    contacts = len(model.contacts()[0])
    print(f"{int(model.mobile.sum())} grains settled in {result.time:.3f} s (simulated)")
    print(f"bed surface at z = {surface / d:.2f} d, solid area fraction {phi:.3f}, {contacts} sliding-spring contacts")
    print(f"largest overlap {model.overlaps().max():.2e} d, fastest grain {np.linalg.norm(model.velocities(), axis=1).max():.2e} m/s")


if __name__ == "__main__":
    main()
