"""``wavebed run``: a case from its bed to its output folder."""

from __future__ import annotations

import sys
from pathlib import Path

from wavebed.bed import load_bed, model_from_bed
from wavebed.build import buoyant_gravity, coupled_model
from wavebed.config import Case
from wavebed.output import output_writers
from wavebed.output.checkpoint import Checkpointer, latest_checkpoint, read_checkpoint
from wavebed.presets import render_case
from wavebed.schedules import AnyOf, TimeInterval, WallTimeInterval
from wavebed.simulation import Simulation


def build_simulation(case: Case, output: Path, *, restart: Path | None = None, progress: bool = False) -> Simulation:
    """The simulation of ``case`` writing into ``output``; from a checkpoint when ``restart``."""
    output.mkdir(parents=True, exist_ok=True)
    bed = load_bed(case.bed_path(), case)
    # Buoyancy, the hydrostatic part of −V_p ∇p, enters as a reduced gravity; the fluid adds the rest.
    model = coupled_model(case, model_from_bed(case, bed, gravity=buoyant_gravity(case)), bed.surface_height)
    attributes = {"case_name": case.name, "case": render_case(case)}
    writers = {
        name: output_writers[name](output, TimeInterval(case.output.interval), attributes=attributes)
        for name in case.output.formats
    }
    c = case.output.checkpoint
    schedules = [s for s in (c.interval and TimeInterval(c.interval), c.wall_time_interval and WallTimeInterval(c.wall_time_interval)) if s]
    writers["checkpoint"] = Checkpointer(output, AnyOf(*schedules), keep=c.keep, metadata={"case_name": case.name})
    simulation = Simulation(
        model,
        dt=case.time.dt,
        stop_time=case.time.end_time,
        check_interval=case.time.check_interval,
        max_overlap=case.time.max_overlap,
        progress=progress,
        output_writers=writers,
    )
    if restart is not None:
        checkpoint = latest_checkpoint(restart)
        if checkpoint is None:
            raise FileNotFoundError(f"no checkpoint in {restart}")
        header, state = read_checkpoint(checkpoint)
        simulation.restore(header, state)
        if progress:
            print(f"restarting from {checkpoint} at t = {simulation.time:.6g} s", file=sys.stderr)
    return simulation


def run_case(case: Case, output: Path, *, restart: Path | None = None, progress: bool = False) -> Simulation:
    output = Path(output)
    simulation = build_simulation(case, output, restart=restart, progress=progress)
    (output / "case.toml").write_text(render_case(case, f"case as run by wavebed into {output.name}"))
    simulation.run()
    return simulation
