"""Benchmark: the extended grid's pressure solve over a fixed 3D bed under a tunnel's free stream,
from 4 × 4 to 32 × 32 columns. Prints, for each size, the conjugate-gradient iterations per
fluid step, the solve's and the whole fluid step's wall time, and beside them, in the same run,
scipy's sparse direct solver (SuperLU) on the same assembled equation: the peer a user would reach
for. Does the iteration count stay flat as the grid grows (the line preconditioner), and the cost
per cell?

    python benchmarks/grid_pressure.py            # 4×4, 8×8, 16×16, 32×32 columns
    python benchmarks/grid_pressure.py --device cuda
    python benchmarks/grid_pressure.py --short    # a quick check that it runs
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as sparse_linalg
import warp as wp

TESTS = Path(__file__).parent.parent / "tests"
sys.path[:0] = [str(TESTS / "verification"), str(TESTS)]  # test_grid, and the conftest it imports
from test_grid import assembled_operator  # noqa: E402  (the test's own assembly of the equation)

from wavebed.dem.bodies import Box, ParticleSet, Wall  # noqa: E402
from wavebed.dem.model import GranularModel  # noqa: E402
from wavebed.physics.contact import ContactLaw  # noqa: E402
from wavebed.fluid.column import stretched_faces  # noqa: E402
from wavebed.fluid.grid import GridModel, GridSettings  # noqa: E402
from wavebed.fluid.coupled import CoupledModel  # noqa: E402
from wavebed.physics.forcing import oscillation  # noqa: E402

D = 2.0e-3
CELL = 4 * D


def bed(columns: int, layers: int = 6, seed: int = 1) -> tuple[ParticleSet, float]:
    """A jittered cubic lattice of fixed grains, 4 × 4 grains per column and ``layers`` deep."""
    side = columns * CELL
    n = int(round(side / D))
    rng = np.random.default_rng(seed)
    i, j, k = np.meshgrid(np.arange(n), np.arange(n), np.arange(layers), indexing="ij")
    position = (np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1) + 0.5) * D
    position[:, :2] += rng.uniform(-0.2, 0.2, (len(position), 2)) * D
    count = len(position)
    return ParticleSet(position=position, diameter=np.full(count, D), density=2650.0, fixed=np.full(count, True)), side


def run(columns: int, steps: int, device: str) -> dict:
    particles, side = bed(columns)
    law = ContactLaw(100.0, 25.0, 5.0e-3, 2.5e-3, math.tan(math.radians(30.0)))
    grains = GranularModel(particles, law, Box(side, True, [Wall((0, 0, 0), (0, 0, 1))], length_y=side), gravity=(0, 0, -6.1), skin=0.2 * D,
                           motion="space", device=device)
    faces = tuple(stretched_faces(0.04, D / 10, uniform_height=8 * D))
    grid = GridModel(GridSettings(faces=faces, length_x=side, length_y=side, nx=columns, ny=columns, smoothing=1.25 * D, max_pressure_iterations=60),
                     oscillation("sine", 2.0, 0.5), device=device)
    model = CoupledModel(grains, grid)
    dt = 1e-4
    model.compute_forces(dt)
    for n in range(5):  # compile, and let the flow start over the bed
        grid.update_porosity()
        grid.step(dt, (n + 1) * dt)
        grid.exchange()
    iterations = []
    phases: dict[str, float] = {}

    def timed(phase: str, action) -> None:
        start = time.perf_counter()
        action()
        if device != "cpu":
            wp.synchronize_device(device)
        phases[phase] = phases.get(phase, 0.0) + time.perf_counter() - start

    solve = {"clear", "factor", "start"} | {name for name in grid.STEP_LAUNCHES if name[-1].isdigit() or name.endswith("_start")}
    for n in range(steps):
        timed("porosity", grid.update_porosity)
        grid.set_time((n + 6) * dt)
        for name in grid.STEP_LAUNCHES:
            timed("pressure solve" if name in solve else name.rstrip("_uvw") if name.startswith("predict") else name, grid._launches[name].launch)
        timed("exchange", grid.exchange)
        iterations.append(grid.pressure_iterations()[0])
    step_time = sum(phases.values()) / steps
    solve_time = phases["pressure solve"] / steps
    matrix = assembled_operator(grid).tocsc()
    b = grid.rhs.numpy().reshape(grid.ny, grid.nx, grid.nz).ravel()
    start = time.perf_counter()
    direct = sparse_linalg.spsolve(matrix, b)
    direct_time = time.perf_counter() - start
    p = grid.p.numpy().reshape(grid.ny, grid.nx, grid.nz).ravel()
    return {
        "columns": f"{columns}×{columns}", "cells": grid.columns * grid.nz, "grains": particles.position.shape[0],
        "iterations": float(np.mean(iterations)), "solve_ms": 1e3 * solve_time, "step_ms": 1e3 * step_time, "direct_ms": 1e3 * direct_time,
        "agreement": float(np.abs(p - direct).max() / max(np.abs(direct).max(), 1e-300)),
        "phases": {name: 1e3 * value / steps for name, value in phases.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--columns", type=int, nargs="+", default=[4, 8, 16, 32])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--short", action="store_true", help="two small grids, few steps")
    args = parser.parse_args()
    columns, steps = ([2, 4], 3) if args.short else (args.columns, args.steps)
    print(f"{'columns':>8} {'cells':>8} {'grains':>7} {'CG iter':>8} {'CG ms':>8} {'step ms':>8} {'SuperLU ms':>11} {'ratio':>7} {'|p-p_LU|/|p|':>13}")
    for n in columns:
        r = run(n, steps, args.device)
        print(f"{r['columns']:>8} {r['cells']:>8} {r['grains']:>7} {r['iterations']:>8.1f} {r['solve_ms']:>8.2f} {r['step_ms']:>8.2f} "
              f"{r['direct_ms']:>11.2f} {r['direct_ms'] / r['solve_ms']:>7.2f} {r['agreement']:>13.1e}")
    print("where a fluid step's time goes at the largest size (ms): " + ", ".join(f"{k} {v:.2f}" for k, v in r["phases"].items()))
    print("ratio: SuperLU's time over the conjugate-gradient solve's (above 1: wavebed faster); CG iter and CG ms: per fluid step, warm-started")


if __name__ == "__main__":
    main()
