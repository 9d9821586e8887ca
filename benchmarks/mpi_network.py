"""Benchmark: this machine's MPI latency and bandwidth between two ranks (ping-pong, the [mpi]
extra's MPI on loopback), and what a decomposed run sends: the ghost bytes each rank sends per
step against the grains it owns, and the cost of gathering 10^6 grains for a writer. From them,
the weak-scaling efficiency projected to 64 and 1,024 ranks of 10^5 grains (docs/parallel.md).

    python benchmarks/mpi_network.py                  # launches itself on 2 ranks (mpiexec of the [mpi] extra)
    python benchmarks/mpi_network.py --grains 2e6     # the decomposed bed's size (and the gather's)
    python benchmarks/mpi_network.py --short          # a quick check that it runs

The projection: a rank of 10^5 grains in a 3D bed (10 layers deep) decomposed in x and y has 8
neighbours, and its ghosts, a strip along its edges, grow as the square root of its grains; a step
costs its compute time (measured here on 1 rank) plus 8 messages of the ghosts measured here
(latency + bytes/bandwidth, not overlapped) plus one allreduce of the rebuild flag, whose latency
grows as log2 of the rank count. Interconnect figures are this loopback's unless given
(--latency, --bandwidth: an InfiniBand HDR link is about 1.5 us and 25 GB/s).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def relaunch(arguments: list[str]) -> None:
    """This script on 2 ranks, when started on one."""
    import subprocess
    import sys

    from wavebed.parallel.communicator import mpiexec_command

    command = mpiexec_command(2, [])[:4] + [str(__file__), *arguments]
    sys.exit(subprocess.run(command).returncode)


def ping_pong(communicator, size: int, repeats: int) -> float:
    """Seconds of one message of ``size`` bytes, one way (half a round trip), best of ``repeats``."""
    buffer = np.zeros(max(size, 1), dtype=np.uint8)
    best = math.inf
    for _ in range(repeats):
        communicator.Barrier()
        start = time.perf_counter()
        if communicator.rank == 0:
            communicator.Send(buffer, dest=1)
            communicator.Recv(buffer, source=1)
        elif communicator.rank == 1:
            communicator.Recv(buffer, source=0)
            communicator.Send(buffer, dest=0)
        best = min(best, (time.perf_counter() - start) / 2)
    return best


def allreduce_time(communicator, repeats: int) -> float:
    flag, out = np.zeros(1, np.int32), np.zeros(1, np.int32)
    best = math.inf
    for _ in range(repeats):
        communicator.Barrier()
        start = time.perf_counter()
        communicator.Allreduce(flag, out, op=MPI_MAX)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grains", type=float, default=2e5, help="grains of the decomposed 3D bed (default 2e5: 10^5 a rank on 2)")
    parser.add_argument("--short", action="store_true", help="a 4000-grain bed, few repeats")
    parser.add_argument("--repeats", type=int, default=1, help="(accepted for the benchmark runner)")
    parser.add_argument("--latency", type=float, help="interconnect latency for the projection [s] (default: measured)")
    parser.add_argument("--bandwidth", type=float, help="interconnect bandwidth for the projection [B/s] (default: measured)")
    args, _ = parser.parse_known_args()
    from wavebed.parallel.communicator import launched_ranks

    if launched_ranks() <= 1:
        import sys

        relaunch(sys.argv[1:])
    from mpi4py import MPI

    global MPI_MAX
    MPI_MAX = MPI.MAX
    world = MPI.COMM_WORLD
    if args.short:
        args.grains = 4000
    latency = ping_pong(world, 8, 200 if args.short else 2000)
    big = 8 << 20
    bandwidth = big / ping_pong(world, big, 3 if args.short else 20)
    reduction = allreduce_time(world, 200 if args.short else 2000)

    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from dem_3d import bed_case

    from wavebed.bed import initial_grains
    from wavebed.build import granular_model
    from wavebed.config import buoyant_gravity

    case = bed_case(int(args.grains), "cpu")
    model = granular_model(case, initial_grains(case), gravity=buoyant_gravity(case), communicator=world)
    dt = case.time.dt
    model.compute_forces(dt)
    model.step(dt, 20)
    steps = 50 if args.short else 200
    world.Barrier()
    start = time.perf_counter()
    model.step(dt, steps)
    world.Barrier()
    step_time = (time.perf_counter() - start) / steps
    sent = model.ghost_bytes_per_step()
    owned = world.allgather(model.owned)
    sent_all = world.allgather(sent)
    world.Barrier()
    start = time.perf_counter()
    model.positions()
    gather = world.allreduce(time.perf_counter() - start, op=MPI.MAX)
    if world.rank == 0:
        print(f"MPI {MPI.Get_library_version().splitlines()[0].strip()} on {world.size} ranks (loopback)")
        print(f"latency {latency * 1e6:.2f} us, bandwidth {bandwidth / 1e9:.2f} GB/s, 1-int allreduce {reduction * 1e6:.2f} us")
        for rank, (n, b) in enumerate(zip(owned, sent_all)):
            print(f"rank {rank}: owns {n} grains, sends {b} bytes a step ({b / n:.1f} B a grain; ghosts {b // 72})")
        print(f"gathering the positions of {model.count} grains to every rank: {gather * 1e3:.1f} ms "
              f"({gather / step_time:.0f} steps of {step_time * 1e3:.2f} ms)")
        per_grain = max(b / n for n, b in zip(owned, sent_all))
        link_latency = args.latency or latency
        link_bandwidth = args.bandwidth or bandwidth
        grains = 1e5
        # the compute of a step of 10^5 grains a rank, from this run's (its ghost exchange included, a slight overestimate)
        compute = step_time * grains / max(owned)
        # a bed of fixed depth cut in x and y: 8 neighbours, the ghosts a strip along the sub-box's
        # four edges (two here, on 2 ranks along x), so twice these, growing as the square root of
        # the grains a rank holds
        ghost_bytes = 2 * per_grain * max(owned) * (grains / max(owned)) ** 0.5
        neighbours = 8
        print(f"projection, 10^5 grains a rank (compute {compute * 1e3:.2f} ms a step, {ghost_bytes / 1e3:.0f} kB of ghosts to "
              f"{neighbours} neighbours, latency {link_latency * 1e6:.1f} us, bandwidth {link_bandwidth / 1e9:.1f} GB/s):")
        for ranks in (64, 1024):
            communication = neighbours * link_latency + ghost_bytes / link_bandwidth + math.log2(ranks) * max(reduction, link_latency)
            print(f"  {ranks:5d} ranks: weak-scaling efficiency {compute / (compute + communication):.1%} "
                  f"(ratio of compute to compute + communication; communication {communication * 1e6:.0f} us a step)")


if __name__ == "__main__":
    main()
