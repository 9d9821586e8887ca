"""Parameter sweeps on Dask: one bed, many runs, a combined table.

``wavebed sweep case.toml --set waves.steepness=1/100,1/60 --set coupling.fluid_every=1,10``
runs every combination of the values, each into its own folder, on a local Dask cluster (one
single-threaded worker process per core) or on the scheduler whose address is given (so Slurm or
PBS through dask-jobqueue). Every run starts from the same bed file; a key that would change the
bed (domain, grains, bed, contact, fluid) is refused.
"""

from __future__ import annotations

import itertools
import json
import shutil
import warnings
from dataclasses import dataclass
from pathlib import Path

from wavebed.bed import BED_SECTIONS, make_bed
from wavebed.analysis.runs import RUN_COLUMNS
from wavebed.config import Case, field_units, key_field, key_value, set_value
from wavebed.errors import CaseFileError
from wavebed.output.table import Column, write_table


@dataclass(frozen=True)
class Variant:
    name: str
    values: dict[str, str]
    case: Case


def parse_sets(sets: list[str]) -> dict[str, list[str]]:
    """``["waves.steepness=1/100,1/60"]`` → ``{"waves.steepness": ["1/100", "1/60"]}``."""
    parsed: dict[str, list[str]] = {}
    for item in sets:
        key, sep, values = item.partition("=")
        if not sep or not values:
            raise CaseFileError(f"--set {item!r}: expected KEY=VALUE[,VALUE...]")
        if key.split(".")[0] in BED_SECTIONS:
            raise CaseFileError(f"--set {key}: [{key.split('.')[0]}] shapes the bed, which every run of a sweep shares")
        parsed[key] = [v.strip() for v in values.split(",") if v.strip()]
    return parsed


def _coerce(value: str):
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def variants(case: Case, sets: dict[str, list[str]]) -> list[Variant]:
    """Every combination of the values, each validated like a case file."""
    keys = list(sets)
    result = []
    for combination in itertools.product(*(sets[k] for k in keys)):
        variant = case
        for key, value in zip(keys, combination):
            variant = set_value(variant, key, _coerce(value))
        name = "_".join(f"{k.split('.')[-1]}={v.replace('/', '-')}" for k, v in zip(keys, combination)) or "run"
        result.append(Variant(name, dict(zip(keys, combination)), variant))
    return result


def run_one(case_text: str, bed_path: str, output: str) -> dict:
    """One run of a sweep (executed on a Dask worker): run it, then summarise it."""
    import tomllib

    from wavebed.analysis.runs import summary_dict
    from wavebed.config import case_from_dict
    from wavebed.output.netcdf import open_particles
    from wavebed.run import run_case

    warnings.simplefilter("ignore")
    case = case_from_dict(tomllib.loads(case_text))
    case.bed.file = bed_path
    simulation = run_case(case, Path(output))
    with open_particles(output) as ds:
        summary = summary_dict(ds)
    summary["wall_time_s"] = simulation.wall_time
    Path(output, "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def run_sweep(case: Case, sets: dict[str, list[str]], output: Path, *, scheduler: str | None = None, workers: int | None = None) -> list[dict]:
    """Make the shared bed, run every variant on Dask, write ``summary.csv`` and ``summary.nc``."""
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    bed_path = output / "bed.nc"
    if not bed_path.exists():
        if case.bed_path().exists():
            shutil.copyfile(case.bed_path(), bed_path)  # the case's own bed, checked in each run
        else:
            make_bed(case, bed_path)
    runs = variants(case, sets)
    summaries = run_jobs([(v.case, bed_path, output / v.name) for v in runs], scheduler=scheduler, workers=workers)
    rows = []
    for variant, summary in zip(runs, summaries):
        rows.append({"run": variant.name, **{key: key_value(variant.case, key) for key in variant.values}, **summary})
    columns = {**RUN_COLUMNS, **{key: Column(_units(key), f"case key {key}") for key in sets}}
    write_table(output, rows, columns, title="wavebed sweep summary", summary=f"One row per run of a sweep of {', '.join(sets) or 'one case'}: the case keys swept and what each run measured.")
    return rows


def _units(key: str) -> str | None:
    field = key_field(key)
    units = field_units(field)
    if units is None and field.annotation in (int, float, bool):
        return "1"
    return units


def run_jobs(jobs: list[tuple[Case, Path, Path]], *, scheduler: str | None = None, workers: int | None = None) -> list[dict]:
    """Run (case, bed file, output folder) jobs on Dask and return their summaries in order:
    on a local cluster of single-threaded worker processes (``workers``, default one per core
    up to 2), or on the scheduler at ``scheduler``."""
    import os

    from dask.distributed import Client, LocalCluster

    from wavebed.presets import render_case

    cluster = None
    if scheduler is None:
        count = workers or max(1, min(2, os.cpu_count() or 1))
        cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        with Client(cluster if cluster is not None else scheduler) as client:
            futures = [
                client.submit(run_one, render_case(case), str(Path(bed).resolve()), str(Path(out).resolve()), key=f"wavebed-{Path(out).name}-{i}", pure=False)
                for i, (case, bed, out) in enumerate(jobs)
            ]
            return client.gather(futures)
    finally:
        if cluster is not None:
            cluster.close()


