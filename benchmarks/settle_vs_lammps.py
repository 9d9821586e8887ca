"""Benchmark: settling a bed with wavebed (Warp, CPU) and with LAMMPS on one core, same problem.

Both codes start from the same grains (wavebed's random placement), use the same linear
spring–dashpot with Coulomb friction and tangential history (LAMMPS ``gran/hooke/history``), the
same constants, dt, skin, buoyant gravity and settling drag, fixed hemispheres as frozen atoms
and a bottom wall; LAMMPS is 2D (``enforce2d``; its y is our z). Prints particle-steps per second
of both and their ratio, each the best of ``--repeats`` alternating runs (this machine's timings
vary by up to 2x from run to run). Speed targets live here, never in the tests.

    python benchmarks/settle_vs_lammps.py            # the paper's bed and a 20,000-grain bed
    python benchmarks/settle_vs_lammps.py --short    # a quick check that it runs
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from wavebed.bed import initial_grains
from wavebed.build import buoyant_gravity, granular_model
from wavebed.config import case_from_dict
from wavebed.physics.contact import effective_mass


def problems(short: bool):
    if short:
        return [("paper bed, short", {"domain": {"length": 0.2}, "grains": {"layers": 6}}, 2000)]
    return [
        ("paper bed (600 grains)", {"domain": {"length": 0.2}, "grains": {"layers": 6}}, 30000),
        ("20,000-grain bed", {"domain": {"length": 1.0, "height": 0.3}, "grains": {"count": 20000}}, 5000),
    ]


def run_wavebed(case, steps: int, device: str) -> tuple[float, int]:
    particles = initial_grains(case)
    model = granular_model(case, particles, gravity=buoyant_gravity(case), background_damping=case.bed.settling_damping)
    dt = case.time.dt
    model.compute_forces(dt)
    model.step(dt, 10)  # compile and warm up outside the timing
    start = time.perf_counter()
    model.step(dt, steps)
    if device != "cpu":
        import warp as wp

        wp.synchronize_device(device)
    return time.perf_counter() - start, model.count


LAMMPS_INPUT = """\
units si
dimension 2
atom_style sphere
boundary p f p
comm_modify vel yes
read_data grains.data
group mobile type 1
group frozen type 2
pair_style gran/hooke/history {kn} {kt} {gamma_n} {gamma_t} {mu} 1
pair_coeff * *
neighbor {skin} bin
neigh_modify delay 0 every 1 check yes exclude type 2 2
fix integrate mobile nve/sphere
fix weight mobile gravity {gravity} vector 0 -1 0
fix drag mobile viscous {drag}
fix bottom mobile wall/gran hooke/history {kn} {kt} {gamma_n_wall} {gamma_t_wall} {mu} 1 yplane 0.0 NULL
fix plane all enforce2d
timestep {dt}
thermo 1000
run 10
run {steps}
"""


def run_lammps(case, steps: int, lammps: str) -> tuple[float, int]:
    particles = initial_grains(case)
    c = case.contact
    mass = float(particles.mass[~particles.fixed][0])
    m_pair, m_wall = effective_mass(mass, mass), effective_mass(mass)
    height = max(case.domain.height, float(particles.position[:, 2].max()) + 0.01)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        lines = [
            "wavebed grains", "", f"{particles.count} atoms", "2 atom types", "",
            f"0 {case.domain.length} xlo xhi", f"-0.002 {height} ylo yhi", "-0.5 0.5 zlo zhi", "", "Atoms # sphere", "",
        ]
        for index, (p, d, fixed) in enumerate(zip(particles.position, particles.diameter, particles.fixed)):
            lines.append(f"{index + 1} {2 if fixed else 1} {float(d)!r} {case.grains.density!r} {float(p[0])!r} {float(p[2])!r} 0.0")
        (folder / "grains.data").write_text("\n".join(lines) + "\n")
        (folder / "in.settle").write_text(
            LAMMPS_INPUT.format(
                kn=c.normal_stiffness, kt=c.tangential_stiffness, mu=c.friction,
                # LAMMPS damps with m_eff γ v: γ = η / m_eff, once for pairs and once for the wall
                gamma_n=c.normal_damping / m_pair, gamma_t=c.tangential_damping / m_pair,
                gamma_n_wall=c.normal_damping / m_wall, gamma_t_wall=c.tangential_damping / m_wall,
                skin=case.time.neighbor_skin * case.grains.diameter, gravity=buoyant_gravity(case),
                drag=case.bed.settling_damping * mass, dt=case.time.dt, steps=steps,
            )
        )
        env = dict(os.environ, OMP_NUM_THREADS="1")
        result = subprocess.run([lammps, "-in", "in.settle", "-log", "none", "-screen", "log.txt"], cwd=folder, env=env, capture_output=True, text=True)
        log = (folder / "log.txt").read_text() if (folder / "log.txt").exists() else result.stdout
        if result.returncode != 0:
            raise RuntimeError(f"LAMMPS failed:\n{log[-3000:]}\n{result.stderr[-2000:]}")
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", log)
    seconds, ran, atoms = loops[-1]
    assert int(ran) == steps
    return float(seconds), int(atoms)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--short", action="store_true", help="a small problem, to check the script runs")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each code; the fastest counts")
    parser.add_argument("--lammps", default=shutil.which("lmp") or shutil.which("lmp_serial"), help="LAMMPS executable (Debian: apt-get install lammps)")
    args = parser.parse_args()
    print(f"{'problem':26s} {'grains':>7s} {'steps':>6s} {'wavebed [p-steps/s]':>20s} {'LAMMPS 1 core':>14s} {'ratio':>6s}")
    for label, sections, steps in problems(args.short):
        case = case_from_dict({**sections, "device": args.device})
        ours, theirs = 0.0, 0.0
        for _ in range(args.repeats):
            seconds, count = run_wavebed(case, steps, args.device)
            ours = max(ours, count * steps / seconds)
            if args.lammps:
                lammps_seconds, atoms = run_lammps(case, steps, args.lammps)
                theirs = max(theirs, atoms * steps / lammps_seconds)
        if args.lammps:
            print(f"{label:26s} {count:7d} {steps:6d} {ours:20.3e} {theirs:14.3e} {ours / theirs:6.2f}")
        else:
            print(f"{label:26s} {count:7d} {steps:6d} {ours:20.3e} {'(no lmp)':>14s}")


if __name__ == "__main__":
    np.seterr(all="raise")
    main()
