"""The angle of repose of a contact law: the slope at which a thick layer of its grains, flowing
down a rough incline, stops (the angle a heap's avalanches leave it at). Bisects the slope between
10° and 40° and prints the bracket beside glass beads' 20.9° (Jop, Forterre & Pouliquen 2006).
Calibrate a sand's rolling resistance by raising --rolling-friction until the bracket holds its
measured angle of repose (dry sand: about 30–35°).

    python examples/angle_of_repose.py [--rolling-friction 0.1] [--rolling epsd] [--device cuda] [--short]
    python examples/angle_of_repose.py --case CASE.toml     # the contact law and grains of a case file
"""

import argparse

from wavebed.analysis.repose import GLASS_BEADS_STOP_ANGLE, inclined_layer, stopping_angle
from wavebed.config import load_case
from wavebed.physics.contact import ContactLaw
from wavebed.physics.contact import rolling_models
from wavebed.short_run import study_shortened


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--diameter", type=float, default=2e-3, help="grain diameter [m]")
    parser.add_argument("--density", type=float, default=2500.0, help="grain density [kg/m³] (glass)")
    parser.add_argument("--friction", type=float, default=0.5, help="sliding friction μ")
    parser.add_argument("--rolling-friction", type=float, default=0.0, help="rolling resistance μ_r")
    parser.add_argument("--rolling", default="constant", choices=rolling_models.names(), help="rolling-resistance model")
    parser.add_argument("--case", help="take the contact law, d50 and density from this case file (the options above then do not apply)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="a layer 8 grains deep, to 8°")
    args = parser.parse_args(argv)
    args.short = args.short or study_shortened("the angle-of-repose example", flag="--short")
    # soft DEM springs: k_n = 1000 N/m for 2 mm grains, as d² for others, so that the overlap under 20
    # layers stays ~0.1 % of d; dashpots as d^2.5 keep the restitution 0.64; k_t = k_n/4
    ratio = args.diameter / 2e-3
    law = ContactLaw(1000.0 * ratio**2, 250.0 * ratio**2, 0.02 * ratio**2.5, 0.01 * ratio**2.5, args.friction,
                     rolling_friction=args.rolling_friction, rolling=args.rolling)
    if args.case:
        case = load_case(args.case)
        law, args.diameter, args.density = case.contact_law(), case.grains.diameter, case.grains.density
        args.friction, args.rolling_friction, args.rolling = law.friction, law.rolling_friction, law.rolling
    size = {"depth": 8.0, "length": 6.0, "width": 4.0} if args.short else {}
    layer = inclined_layer(law, args.diameter, args.density, device=args.device, **size)
    tolerance = 8.0 if args.short else 1.0
    hold = {"spin_up": 0.1, "hold": 0.2} if args.short else {}
    print(f"tilting a layer of {layer.mobile.sum()} grains, bisecting between 10° and 40° to {tolerance:g}°:", flush=True)

    def report(angle, stops):
        print(f"  {angle:5.2f}°: {'stops' if stops else 'flows'}", flush=True)

    stops, flows = stopping_angle(layer, tolerance=tolerance, report=report, **hold)
    print(f"{layer.mobile.sum()} grains of {args.diameter * 1e3:g} mm, μ = {args.friction:g}, μ_r = {args.rolling_friction:g} "
          f"({args.rolling}): the layer stops at {stops:.1f}° and flows at {flows:.1f}° (glass beads stop at {GLASS_BEADS_STOP_ANGLE}°)")


if __name__ == "__main__":
    main()
