"""Fine sand in suspension under a steady open-channel current, against Rouse's profile: grains
between a reflecting plane at 0.1 h and the surface, carried by the water column's turbulence as
the chosen fluctuation model lets them (docs/model.md). Prints the equilibrium concentration beside
the column's own equilibrium exp(−∫ w_s/ν_t dz) and Rouse's [((h − z)/z)(a/(h − a))]^P, the fitted
exponent against P = w_s/(κ u*), and draws them (``--figure``).

    python examples/suspension_rouse.py                            # Langevin with Thomson's drift: P fits
    python examples/suspension_rouse.py --model random_walk        # D = 0.165 nu_t: the grains stay low
    python examples/suspension_rouse.py --diameter 0.2e-3 --shear-velocity 0.04 [--device cuda] [--short]
"""

import argparse

import numpy as np

from wavebed.analysis.suspension import (OpenChannel, column_equilibrium, concentration_counts, fitted_rouse_exponent,
                                         open_channel_suspension, rouse_profile)
from wavebed.physics.closures import KAPPA
from wavebed.physics.drag import terminal_velocity
from wavebed.physics.fluctuations import fluctuation_models
from wavebed.short_run import study_shortened

def draw(path, z, measured, equilibrium, rouse, depth, model_name, fitted, exponent):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(4.5, 4.5))
    axes.semilogx(measured, z / depth, "o", label=f"wavebed, {model_name} (fitted P = {fitted:.2f})")
    axes.semilogx(equilibrium, z / depth, "-", label=r"$\exp(-\int w_s/\nu_t\,dz)$, the column's $\nu_t$")
    axes.semilogx(rouse, z / depth, "--", label=f"Rouse, P = w_s/(κu*) = {exponent:.2f}")
    axes.set_xlabel("c / c(z₀)")
    axes.set_ylabel("z / h")
    axes.legend(fontsize=7, loc="lower left")
    figure.tight_layout()
    figure.savefig(path, dpi=150)
    plt.close(figure)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default="langevin_well_mixed", choices=fluctuation_models.names(), help="column.velocity_fluctuations")
    parser.add_argument("--diameter", type=float, default=0.15e-3, help="grain diameter [m] (fine sand)")
    parser.add_argument("--density", type=float, default=2650.0, help="grain density [kg/m³] (quartz)")
    parser.add_argument("--shear-velocity", type=float, default=0.05, help="u* of the current [m/s]")
    parser.add_argument("--depth", type=float, default=0.05, help="flow depth h [m]")
    parser.add_argument("--grains", type=int, default=2000)
    parser.add_argument("--settle", type=float, default=6.0, help="seconds to equilibrium before sampling")
    parser.add_argument("--sample", type=float, default=6.0, help="seconds sampled")
    parser.add_argument("--figure", default="suspension_rouse.png", help="where to draw the profiles (empty: none)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="300 grains, 0.1 s, no figure: a check that it runs")
    args = parser.parse_args(argv)
    args.short = args.short or study_shortened("the suspension example", flag="--short")
    if args.short:
        args.grains, args.settle, args.sample, args.figure = 300, 0.05, 0.05, ""
    depth = args.depth
    channel = OpenChannel(depth=depth, shear_velocity=args.shear_velocity, floor=0.1 * depth)
    settling = terminal_velocity(args.diameter, args.density, channel.density, channel.density * channel.viscosity, channel.gravity)
    response = settling / (channel.gravity * (1.0 - channel.density / args.density))  # τ_p = w_s/g′
    dt = min(1.0e-4, response / 20.0)
    model = open_channel_suspension(channel, args.model, diameter=args.diameter, grain_density=args.density, grains=args.grains,
                                    dt=dt, device=args.device)
    edges = np.linspace(0.15 * depth, 0.6 * depth, 10)
    counts = concentration_counts(model, dt=dt, settle=args.settle, sample=args.sample, edges=edges)
    z = 0.5 * (edges[1:] + edges[:-1])
    exponent = settling / (KAPPA * args.shear_velocity)
    measured = counts / max(counts[0], 1e-12)
    equilibrium = column_equilibrium(model, z, settling)
    rouse = rouse_profile(z, depth, z[0], exponent)
    print(f"{args.diameter * 1e3:g} mm grains, w_s = {settling:.4g} m/s (Schiller-Naumann), u* = {args.shear_velocity:g} m/s, "
          f"P = w_s/(kappa u*) = {exponent:.3f}; {args.model}, {args.grains} grains, {args.settle:g} s then {args.sample:g} s sampled")
    print(f"{'z/h':>6s} {'grains':>8s} {'c/c0':>8s} {'column':>8s} {'Rouse':>8s}")
    for row in zip(z / depth, counts, measured, equilibrium, rouse):
        print(f"{row[0]:6.3f} {row[1]:8.1f} {row[2]:8.4f} {row[3]:8.4f} {row[4]:8.4f}")
    lower = (z < 0.3 * depth) & (counts > 0)
    fitted = fitted_rouse_exponent(z[lower], counts[lower], depth) if lower.sum() >= 2 else float("nan")
    print(f"Rouse's exponent fitted from 0.15 h to 0.3 h: {fitted:.3f} against P = {exponent:.3f}")
    if args.figure:
        draw(args.figure, z, measured, equilibrium, rouse, depth, args.model, fitted, exponent)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
