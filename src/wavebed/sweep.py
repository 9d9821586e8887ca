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
from wavebed.errors import CaseFileError, FolderHoldsRun, OutputError, WavebedError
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


def run_sweep(case: Case, sets: dict[str, list[str]], output: Path, *, scheduler: str | None = None, workers: int | None = None, **options) -> list[dict]:
    """Make the shared bed, run every variant on Dask, write ``summary.csv`` and ``summary.nc``;
    ``options`` go to :func:`run_jobs` (overwrite, scheduler_timeout, progress)."""
    output = Path(output)
    runs = variants(case, sets)
    check_job_folders([(v.case, None, output / v.name) for v in runs], overwrite=options.get("overwrite", False))
    bed_path = output / "bed.nc"
    if not bed_path.exists():
        if case.bed_path().exists():
            shutil.copyfile(case.bed_path(), bed_path)  # the case's own bed, checked in each run
        else:
            make_bed(case, bed_path)
    summaries = run_jobs([(v.case, bed_path, output / v.name) for v in runs], scheduler=scheduler, workers=workers, **options)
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


SCHEDULER_TIMEOUT = 10.0
"""Seconds to wait for a Dask scheduler given by address to answer (``--scheduler-timeout``)."""


def check_job_folders(jobs: list[tuple[Case, Path, Path]], *, overwrite: bool) -> None:
    """Before anything runs: refuse job folders that hold another run (unless ``overwrite``)."""
    from wavebed.run import prepare_output

    held = []
    for _, _, folder in jobs:
        try:
            prepare_output(Path(folder), restart=False, overwrite=overwrite)
        except FolderHoldsRun:
            held.append(folder)
    if held:
        others = f" and {len(held) - 1} more" if len(held) > 1 else ""
        raise OutputError(f"{held[0]}{others} already hold runs: replace them with --overwrite, or choose another output folder")


def run_jobs(jobs: list[tuple[Case, Path, Path]], *, scheduler: str | None = None, workers: int | None = None,
             overwrite: bool = False, scheduler_timeout: float = SCHEDULER_TIMEOUT, progress: bool = False) -> list[dict]:
    """Run (case, bed file, output folder) jobs on Dask and return their summaries in order:
    on a local cluster of single-threaded worker processes (``workers``, default one per core
    up to 2), or on the scheduler at ``scheduler``. A folder holding another run is refused
    before any job starts, unless ``overwrite``. ``progress`` shows one bar over the jobs."""
    import os

    from dask.distributed import Client, LocalCluster, as_completed

    from wavebed.presets import render_case

    check_job_folders(jobs, overwrite=overwrite)
    cluster = None
    if scheduler is None:
        count = workers or max(1, min(2, os.cpu_count() or 1))
        cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        try:
            client = Client(cluster if cluster is not None else scheduler, timeout=scheduler_timeout)
        except (OSError, TimeoutError) as error:
            raise WavebedError(f"--scheduler {scheduler}: no Dask scheduler answered within {scheduler_timeout:g} s ({type(error).__name__}); "
                               "check the address, or leave --scheduler out for a local cluster") from None
        with client:
            futures = [
                client.submit(run_one, render_case(case), str(Path(bed).resolve()), str(Path(out).resolve()), key=f"wavebed-{Path(out).name}-{i}", pure=False)
                for i, (case, bed, out) in enumerate(jobs)
            ]
            if progress:
                _show_progress(futures, as_completed)
            return client.gather(futures)
    finally:
        if cluster is not None:
            cluster.close()


def _show_progress(futures, as_completed) -> None:
    """One bar over the runs, done/total with an ETA, on stderr; the runs themselves print nothing."""
    import sys

    from tqdm import tqdm

    with tqdm(total=len(futures), unit="run", desc="runs", file=sys.stderr, mininterval=1.0, disable=None) as bar:
        for _ in as_completed(futures):
            bar.update()


