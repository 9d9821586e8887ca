"""``wavebed validate``: the water column against experiments, in one command, with a report.

Four validation cases:

* **Onset of motion in an oscillating water tunnel.** 2 mm quartz, T = 2 s and 5 s, the free
  stream's amplitude U₁ scanned around the threshold, for each grain model (``GRAIN_MODELS``).
  Each run lasts two periods; a run moves when at least ``ONSET_SHARE`` of the surface grains
  leave their pockets in the second period (:func:`wavebed.analysis.runs.surface_motion`; the
  first period compacts the fresh bed). The
  onset's Shields number, θ = ½ f_w U₁²/((s − 1) g d) with Swart's (1974) f_w at k_s = 2.5 d (the
  convention of the data Soulsby & Whitehouse 1997 fitted), is reported beside their critical
  value, 0.040 for 2 mm quartz, and Komar & Miller's (1973) critical orbital velocity; and the
  simulated peak bed shear stress of the column, as a Shields number too.
* **The paper's case A in both modes.** The steepness scan of ``wavebed reproduce`` (h = 5 cm,
  T = 2 s), two periods from one bed, with the paper's imposed wave (``in_bed``) and with the
  water column driven by the same waves (``column``), by the same criterion: where does the
  onset move?
* **Bedload in a quasi-2D flume**: Frey (2014), experiments 6, 14 and 20, as Maurin et al. (2015)
  simulated them (the ``frey2014`` presets): 6 mm glass beads one bead wide down a 10 % slope
  under three flow depths. The time-averaged solid fraction and bead velocity profiles against
  the measured ones (``wavebed/data/frey2014_exp{6,14,20}.csv``), the bed surface and the
  transport rate q = ∫ φ u dz.
* **Sheet flow in an oscillating water tunnel.** 2 mm quartz at θ_max = 0.5, 1 and 2, a 3D bed
  40 layers deep: the half-cycle transport against Ribberink (1998), Nielsen (1992) and
  Meyer-Peter–Müller, the sheet layer against Dohmen-Janssen et al.'s 13 θ d.

The quartz of the tunnel cases is modelled twice (``GRAIN_MODELS``): as smooth spheres, and as
spheres that resist rolling as sand does. Frey's glass beads are spheres; case A is the paper's.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

from wavebed.config import set_value
from wavebed.output.table import write_table
from wavebed.studies.sweep import run_jobs, study_folder
from wavebed.studies.validate.cases import GRAIN_MODELS, case_a, flume_cases, shared_bed, sheet_flow_cases, tunnel_cases, tunnel_preset
from wavebed.studies.validate.flume import measure_flume
from wavebed.studies.validate.onset import CRITICAL_SHIELDS_SCATTER, ONSET_SHARE, ROW_COLUMNS, measure, onset
from wavebed.studies.validate.report import write_report
from wavebed.studies.validate.settings import Settings
from wavebed.studies.validate.sheet_flow import SHEET_COLUMNS, measure_sheet_flow

__all__ = ["CRITICAL_SHIELDS_SCATTER", "GRAIN_MODELS", "ONSET_SHARE", "Settings", "onset", "sheet_flow_cases", "tunnel_cases", "tunnel_preset", "validate"]


def validate(output: Path, *, settings: Settings = Settings(), scheduler: str | None = None, workers: int | None = None, **options) -> Path:
    """Run the validation cases into ``output``; returns the report's path. ``options`` go to
    :func:`wavebed.studies.sweep.run_jobs` (overwrite, resume, scheduler_timeout, progress, ranks_per_run)."""
    output = Path(output)
    with study_folder(output):
        warnings.simplefilter("ignore")
        jobs, labels = [], []
        for grains in settings.grains:
            for period, base in tunnel_cases(settings, grains).items():
                bed = shared_bed(base, output / f"tunnel_{grains}_bed.nc")
                for velocity in settings.velocities[period]:
                    case = set_value(base, "forcing.velocity_amplitude", velocity)
                    name = f"tunnel_{grains}_T={period:g}_U={velocity:g}"
                    jobs.append((case, bed, output / name))
                    labels.append(("tunnel", grains, name, case))
        base = case_a(settings)
        bed = shared_bed(base, output / "case_a_bed.nc")
        for fluid in ("in_bed", "column"):
            for steepness in settings.steepness:
                case = set_value(set_value(base, "coupling.fluid", fluid), "waves.steepness", steepness)
                name = f"case_a_{fluid}_HL={steepness.replace('/', '-')}"
                jobs.append((case, bed, output / name))
                labels.append(("case_a", "spheres", name, case))
        flumes = {experiment: (case, shared_bed(case, output / f"flume_exp{experiment}_bed.nc"), output / f"flume_frey2014_exp{experiment}")
                  for experiment, case in flume_cases(settings).items()}
        sheet_runs = []  # (grain model, θ_max, case, bed file, output folder)
        for grains, (sheet_base, runs) in sheet_flow_cases(settings).items():
            bed_sheet = shared_bed(sheet_base, output / f"sheet_flow_{grains}_bed.nc")
            sheet_runs += [(grains, theta, case, bed_sheet, output / f"sheet_flow_{grains}_theta={theta:g}") for theta, case in runs.items()]
        # the longest runs (the highest θ) first, so that the others fill the workers around them
        jobs[:0] = [(case, bed_file, folder) for _, _, case, bed_file, folder in sorted(sheet_runs, key=lambda run: -run[1])]
        jobs[len(sheet_runs):len(sheet_runs)] = list(flumes.values())
        run_jobs(jobs, scheduler=scheduler, workers=workers, **options)
        rows = [measure(kind, output / name, case, grains) for kind, grains, name, case in labels]
        write_table(output, rows, ROW_COLUMNS, title="wavebed validation of the water column",
                    summary="One row per validation run: onset of motion in a tunnel and under case A's waves.")
        measured = [measure_flume(folder, case, experiment) for experiment, (case, _, folder) in flumes.items()]
        scalars = {f"exp{f['experiment']}": {key: value for key, value in f.items() if isinstance(value, float)} for f in measured}
        (output / "flume.json").write_text(json.dumps(scalars, indent=2))
        sheet = [measure_sheet_flow(folder, case, theta, grains) for grains, theta, case, _, folder in sheet_runs]
        write_table(output, sheet, SHEET_COLUMNS, title="wavebed validation: sheet flow in a tunnel", stem="sheet_flow",
                    summary="One row per sheet-flow run: half-cycle transport beside Ribberink (1998), Nielsen (1992) and Meyer-Peter–Müller, and the sheet layer.")
        return write_report(output, rows, measured, sheet, quick=settings.machinery_check)
