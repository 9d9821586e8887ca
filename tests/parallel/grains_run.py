"""Step a bed of grains alone on however many ranks this was launched on (serially without mpiexec)
and save what a writer would read, by global id: what tests/mpi compares to the bit.

    python tests/mpi/grains_run.py 2d 5000 serial.npz
    mpiexec -n 3 python tests/mpi/grains_run.py 2d 5000 three.npz [--restart-from two.npz --restart-steps 2000]
"""

from __future__ import annotations

import argparse

import numpy as np

from wavebed.bed import initial_grains
from wavebed.build.grains import granular_model
from wavebed.config import case_from_dict
from wavebed.parallel.communicator import world

BEDS = {
    # the paper's quasi-2D slice, periodic in x, with rolling springs
    "2d": {"domain": {"length": 0.03, "height": 0.06}, "grains": {"count": 150},
           "contact": {"rolling": "epsd", "rolling_friction": 0.1}},
    # a 3D bed periodic in x and y
    "3d": {"domain": {"length": 0.024, "width": 0.012, "height": 0.05}, "grains": {"count": 400},
           "contact": {"rolling": "epsd", "rolling_friction": 0.1}},
    # a 3D flume: side walls in y, walls at both ends of x
    "3d-walls": {"domain": {"length": 0.024, "width": 0.012, "height": 0.05, "periodic_x": False}, "grains": {"count": 300}},
}
TILT = 0.35
"""A bed on a slope (gravity tilted by this angle [rad] in x) flows, so grains cross the sub-boxes and the periodic ends."""


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("bed", choices=sorted(BEDS))
    parser.add_argument("steps", type=int)
    parser.add_argument("output")
    parser.add_argument("--restart-from", help="a state saved by --save-state, to continue from")
    parser.add_argument("--save-state", help="where to save the final state_dict")
    parser.add_argument("--unordered", action="store_true", help="time.ordered_sums = false: the faster sums")
    parser.add_argument("--kick", action="store_true", help="send the highest grain two sub-boxes along x in its first step")
    args = parser.parse_args()
    # the serial run sums in the order a decomposed one does (time.ordered_sums)
    case = case_from_dict({"coupling": {"mode": "none"}, "time": {"ordered_sums": not args.unordered}, **BEDS[args.bed]}, "mpi-test")
    communicator = world()
    particles = initial_grains(case)
    if args.kick:
        top = int(np.argmax(particles.position[:, 2]))
        particles.velocity[top, 0] = 0.5 * case.domain.length / case.time.dt
    g = 9.81 * 0.6
    model = granular_model(case, particles, gravity=g, communicator=communicator)
    model.set_body_force((g * np.sin(TILT), 0.0, -g * np.cos(TILT)), 0.0)
    dt = case.time.dt
    if args.restart_from:
        with np.load(args.restart_from) as saved:
            model.load_state_dict({name: saved[name] for name in saved.files})
    for _ in range(10):
        model.step(dt, args.steps // 10)
    result = {"x": model.positions(), "v": model.velocities(), "omega": model.angular_velocities(), "image": model.images()}
    state = model.state_dict()
    rank = 0 if communicator is None else communicator.rank
    migrations = communicator.allreduce(model.migrations) if communicator is not None else 0
    redistributions = model.redistributions if communicator is not None else 0
    if rank == 0:
        np.savez(args.output, rebuilds=model.rebuilds, redistributions=redistributions, migrations=migrations, **result)
        if args.save_state:
            np.savez(args.save_state, **state)


if __name__ == "__main__":
    main()
