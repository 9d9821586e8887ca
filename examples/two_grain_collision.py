"""Two grains of the paper collide head-on: measured restitution and contact time beside the
analytic linear spring–dashpot answer (MODEL.md §5: e ≈ 0.72, t_c ≈ 0.74 ms).

    python examples/two_grain_collision.py [--device cuda] [--short]
"""

import argparse
import math

from wavebed.dem.bodies import Box, ParticleSet
from wavebed.dem.model import GranularModel
from wavebed.physics.contact import ContactLaw
from wavebed.physics.collisions import contact_duration, effective_mass, restitution_coefficient


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="coarser time step")
    args = parser.parse_args(argv)
    d, rho, speed = 2e-3, 2650.0, 0.1
    law = ContactLaw(100.0, 25.0, 5e-3, 2.5e-3, math.tan(math.radians(30)))
    particles = ParticleSet(
        position=[[0.05, 0, 0.01], [0.05 + 1.0001 * d, 0, 0.01]], diameter=[d, d], density=rho,
        fixed=[False, False], velocity=[[speed, 0, 0], [-speed, 0, 0]],
    )
    model = GranularModel(particles, law, Box(0.2, True, []), gravity=(0, 0, 0), skin=0.2 * d, device=args.device)
    dt = 1e-5 if args.short else 1e-6
    model.compute_forces(dt)
    steps_in_contact, touching = 0, False
    while True:
        model.step(dt)
        now = model.overlaps().max() > 0
        steps_in_contact += now
        if touching and not now:
            break
        touching = touching or now
    v = model.velocities()
    m_eff = effective_mass(particles.mass[0], particles.mass[1])
    print(f"restitution  {(v[1, 0] - v[0, 0]) / (2 * speed):.4f}  (analytic {restitution_coefficient(100.0, 5e-3, m_eff):.4f})")
    print(f"contact time {steps_in_contact * dt * 1e3:.4f} ms (analytic {contact_duration(100.0, 5e-3, m_eff) * 1e3:.4f} ms)")


if __name__ == "__main__":
    main()
