"""The same granular problem in LAMMPS, for the benchmarks: wavebed's grains (fixed ones frozen),
``gran/hooke/history`` with wavebed's constants, buoyant gravity, the settling drag and a bottom
wall, in 2D (``enforce2d``, LAMMPS's y our z) or 3D (periodic in x and y). Returns the loop time
LAMMPS reports for ``steps`` steps, on ``ranks`` MPI ranks."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from wavebed.config import buoyant_gravity
from wavebed.physics.collisions import effective_mass

INPUT = """\
units si
dimension {dimension}
atom_style sphere
boundary {boundary}
comm_modify vel yes
read_data grains.data
group mobile type 1
group frozen type 2
pair_style gran/hooke/history {kn} {kt} {gamma_n} {gamma_t} {mu} 1
pair_coeff * *
neighbor {skin} bin
neigh_modify delay 0 every 1 check yes exclude type 2 2
fix integrate mobile nve/sphere
fix weight mobile gravity {gravity} vector {down}
fix drag mobile viscous {drag}
fix bottom mobile wall/gran hooke/history {kn} {kt} {gamma_n_wall} {gamma_t_wall} {mu} 1 {plane} 0.0 NULL
{extra}
timestep {dt}
thermo 1000
run 10
run {steps}
"""


def find_lammps() -> str | None:
    return shutil.which("lmp") or shutil.which("lmp_serial")


def run_lammps(case, particles, steps: int, lammps: str, *, ranks: int = 1) -> tuple[float, int]:
    """(loop seconds, atoms) of ``steps`` LAMMPS steps of ``particles`` under ``case``."""
    c = case.contact
    three_d = bool(case.domain.width)
    mass = float(particles.mass[~particles.fixed][0])
    m_pair, m_wall = effective_mass(mass, mass), effective_mass(mass)
    height = max(case.domain.height, float(particles.position[:, 2].max()) + 0.01)
    lines = ["wavebed grains", "", f"{particles.count} atoms", "2 atom types", "", f"0 {case.domain.length} xlo xhi"]
    if three_d:
        lines += [f"0 {case.domain.width} ylo yhi", f"-0.002 {height} zlo zhi"]
    else:
        lines += [f"-0.002 {height} ylo yhi", "-0.5 0.5 zlo zhi"]
    lines += ["", "Atoms # sphere", ""]
    for index, (p, d, fixed) in enumerate(zip(particles.position, particles.diameter, particles.fixed)):
        y, z = (float(p[1]), float(p[2])) if three_d else (float(p[2]), 0.0)
        lines.append(f"{index + 1} {2 if fixed else 1} {float(d)!r} {case.grains.density!r} {float(p[0])!r} {y!r} {z!r}")
    text = INPUT.format(
        dimension=3 if three_d else 2, boundary="p p f" if three_d else "p f p",
        kn=c.normal_stiffness, kt=c.tangential_stiffness, mu=c.friction,
        # LAMMPS damps with m_eff γ v: γ = η / m_eff, once for pairs and once for the wall
        gamma_n=c.normal_damping / m_pair, gamma_t=c.tangential_damping / m_pair,
        gamma_n_wall=c.normal_damping / m_wall, gamma_t_wall=c.tangential_damping / m_wall,
        skin=case.time.neighbor_skin * case.grains.diameter, gravity=buoyant_gravity(case),
        down="0 0 -1" if three_d else "0 -1 0", plane="zplane" if three_d else "yplane",
        extra="" if three_d else "fix plane all enforce2d",
        drag=case.bed.settling_damping * mass, dt=case.time.dt, steps=steps,
    )
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        (folder / "grains.data").write_text("\n".join(lines) + "\n")
        (folder / "in.settle").write_text(text)
        env = dict(os.environ, OMP_NUM_THREADS="1")
        command = [lammps, "-in", "in.settle", "-log", "none", "-screen", "log.txt"]
        if ranks > 1:
            # LAMMPS's own MPI (Debian's is Open MPI), not an mpirun of another MPI earlier on the PATH (the mpich wheel's)
            launcher = shutil.which("mpirun.openmpi") or "mpirun"
            command = [launcher, "--allow-run-as-root", "-np", str(ranks), *command]
        result = subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True)
        log = (folder / "log.txt").read_text() if (folder / "log.txt").exists() else result.stdout
        if result.returncode != 0:
            raise RuntimeError(f"LAMMPS failed:\n{log[-3000:]}\n{result.stderr[-2000:]}")
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", log)
    seconds, ran, atoms = loops[-1]
    assert int(ran) == steps
    return float(seconds), int(atoms)
