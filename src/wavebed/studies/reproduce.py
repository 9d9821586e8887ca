"""``wavebed reproduce oda1995``: the paper's study in one command (MODEL.md §7–§8).

Case A (h = 5 cm, T = 2 s) at H/L = 1/100, 1/60, 1/40, 1/20, 3/50 and case B (h = 50 cm, T = 4 s)
at 1/100, 2/100, 5/100, one period each from one settled bed per case, run on Dask; then a
Markdown report with the paper's Figs. 3–7, a table per run, the simulated onset of motion beside
equation (1) and the paper's ≈ 1/60, and a plain sentence on each of the paper's findings.

Near the threshold the answer depends on the random packing (a few loosely perched surface grains
decide whether anything moves at 1/100), so case A's steepness scan is repeated on ``beds``
realisations of its bed (seeds 1, 2, …) and the onset is reported for each; figures and the other
findings use the first bed.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from wavebed.bed import make_bed
from wavebed.config import Case, set_value
from wavebed.build.forcing import free_stream_amplitude
from wavebed.physics import thresholds, waves
from wavebed.presets import preset_case
from wavebed.analysis.runs import RUN_COLUMNS
from wavebed.output.table import Column, write_table
from wavebed.studies.sweep import run_jobs, study_folder
from wavebed.analysis import figures
from wavebed.analysis.runs import moving_layer_thickness, phase_snapshots
from wavebed.analysis.runs import trajectory_roughness, velocity_profile
from wavebed.output.netcdf import open_particles, open_tracks

STEEPNESS = {"oda1995-a": ["1/100", "1/60", "1/40", "1/20", "3/50"], "oda1995-b": ["1/100", "2/100", "5/100"]}
"""The paper's runs: the figures and findings are made from these."""
ONSET_SCAN = ["1/150", *STEEPNESS["oda1995-a"]]
"""Case A's steepness scan for the onset of motion, on every bed realisation: the paper's runs and
one gentler wave, so that an onset at or below 1/100 is bracketed too."""
PAPER_ONSET = 1 / 60
TRACK_INTERVAL = 1.0e-3
"""Fig. 6's trajectories are written every millisecond (2000 points a period), not drawn through
the 16 snapshots a period, so their roughness is the grain's, not the sampling's."""


@dataclass(frozen=True)
class Settings:
    """What the reproduction runs: the paper's domain and one period, or a quick variant."""

    length: float = 0.2
    periods: float = 1.0
    fluid_every: int = 10
    snapshots_per_period: int = 16
    beds: int = 3
    """Realisations of case A's bed (seeds 1 … beds) over which its onset of motion is scanned."""

    @classmethod
    def quick(cls) -> "Settings":
        return cls(length=0.04, periods=0.5, fluid_every=10, snapshots_per_period=16, beds=2)


def cases(settings: Settings) -> dict[str, Case]:
    result = {}
    for preset in STEEPNESS:
        case = preset_case(preset)
        case = set_value(case, "domain.length", settings.length)
        case = set_value(case, "coupling.fluid_every", settings.fluid_every)
        period = case.waves.period
        case = set_value(case, "time.end_time", settings.periods * period)
        case = set_value(case, "output.interval", period / settings.snapshots_per_period)
        case = set_value(case, "output.formats", ["netcdf"])
        case = set_value(case, "output.checkpoint.interval", settings.periods * period)
        if preset == "oda1995-a":  # Fig. 6: the surface grain from mid-domain, every millisecond
            case = set_value(case, "output.tracks.surface_near", [0.5 * settings.length])
            case = set_value(case, "output.tracks.interval", TRACK_INTERVAL)
        result[preset] = case
    return result


def run_name(preset: str, steepness: str, seed: int = 1) -> str:
    return f"{preset}_HL={steepness.replace('/', '-')}" + (f"_bed{seed}" if seed != 1 else "")


def bed_name(preset: str, seed: int = 1) -> str:
    return f"{preset}_bed" + (f"{seed}" if seed != 1 else "") + ".nc"


def reproduce(output: Path, *, settings: Settings = Settings(), scheduler: str | None = None, workers: int | None = None, **options) -> Path:
    """Run the study into ``output`` and write ``output/report.md``; returns the report's path.
    ``options`` go to :func:`wavebed.studies.sweep.run_jobs` (overwrite, resume, scheduler_timeout, progress, ranks_per_run)."""
    output = Path(output)
    with study_folder(output):
        warnings.simplefilter("ignore")
        jobs, labels = [], []
        for preset, base in cases(settings).items():
            for seed in range(1, (settings.beds if preset == "oda1995-a" else 1) + 1):
                seeded = set_value(base, "bed.seed", seed)
                bed = output / bed_name(preset, seed)
                seeded.bed.file = str(bed)
                if not bed.exists():
                    make_bed(seeded, bed)
                for steepness in ONSET_SCAN if preset == "oda1995-a" else STEEPNESS[preset]:
                    case = set_value(seeded, "waves.steepness", steepness)
                    jobs.append((case, bed, output / run_name(preset, steepness, seed)))
                    labels.append((preset, steepness, seed, case))
        summaries = run_jobs(jobs, scheduler=scheduler, workers=workers, **options)
        rows = [run_row(preset, steepness, seed, case, summary) for (preset, steepness, seed, case), summary in zip(labels, summaries)]
        report = write_report(output, rows, settings)
        write_table(output, rows, ROW_COLUMNS, title="wavebed reproduction of Oda, Shigematsu & Wada",
                    summary="One row per run of the source paper's study: the case, its wave, and what the run measured.")
        return report


ROW_COLUMNS = {
    "case": Column(None, "preset of the run"),
    "bed_seed": Column("1", "seed of the bed realisation"),
    "steepness": Column(None, "wave steepness H/L as written"),
    "steepness_value": Column("1", "wave steepness H/L"),
    "height_m": Column("m", "wave height H"),
    "near_bed_velocity_m_s": Column("m s-1", "near-bed orbital velocity amplitude of linear theory"),
    "shields_laminar": Column("1", "Shields number with the laminar wave friction factor"),
    "moving_layer_crest_d": Column("1", "moving-layer thickness under the crest, in grain diameters (case B)"),
    **RUN_COLUMNS,
}


def run_row(preset: str, steepness: str, seed: int, case: Case, summary: dict) -> dict:
    w, g = case.waves, case.fluid
    height = waves.wave_height(w.steepness, w.depth, w.period, g.gravity)
    u_b = free_stream_amplitude(case)
    shields = thresholds.shields_number(u_b, w.period, case.grains.diameter, case.grains.density / g.density, g.kinematic_viscosity)
    return {
        "run": run_name(preset, steepness, seed),
        "case": preset,
        "bed_seed": seed,
        "steepness": steepness,
        "steepness_value": w.steepness,
        "height_m": height,
        "near_bed_velocity_m_s": u_b,
        "shields_laminar": shields,
        **summary,
    }


def s_shaped(z: np.ndarray, u: np.ndarray) -> bool:
    """An S-shaped profile: at least two inflection points (sign changes of the second difference
    of the 3-point-smoothed profile) where the grains move (|u| > 1 mm/s)."""
    keep = np.isfinite(u)
    z, u = z[keep], u[keep]
    if len(u) < 5:
        return False
    smooth = np.convolve(u, np.ones(3) / 3, mode="same")[1:-1]
    moving = np.abs(smooth[1:-1]) > 1e-3
    curvature = np.diff(smooth, 2)[moving]
    return int(np.sum(np.diff(np.sign(curvature[curvature != 0])) != 0)) >= 2


def _fraction(x: float) -> str:
    f = Fraction(x).limit_denominator(200)
    return f"{f.numerator}/{f.denominator}"


def onset_range(rows: list[dict]) -> tuple[float, float]:
    """(largest steepness without motion below the onset, smallest steepness with motion) of one
    bed's scan; NaN where there is none."""
    moving = [r["steepness_value"] for r in rows if r["regime"] != "no motion"]
    onset = min(moving, default=math.nan)
    below = max((r["steepness_value"] for r in rows if r["regime"] == "no motion" and r["steepness_value"] < onset), default=math.nan)
    return below, onset


def onset_text(below: float, onset: float) -> str:
    if not math.isfinite(onset):
        return "above the largest steepness run"
    if math.isfinite(below):
        return f"between H/L = {_fraction(below)} and {_fraction(onset)}"
    return f"at or below H/L = {_fraction(onset)}"


def write_report(output: Path, every_bed: list[dict], settings: Settings) -> Path:
    """The report from the rows of every run (every bed realisation); figures and the paper's
    findings come from the first bed's runs of the paper's steepnesses."""
    study = Study(output, every_bed)
    study.data = {row["run"]: open_particles(output / row["run"]).load() for row in every_bed}
    study.tracks = {row["run"]: open_tracks(output / row["run"]).load() for row in every_bed if (output / row["run"] / "tracks.nc").exists()}
    for r in every_bed:
        ds = study.data[r["run"]]
        r["moving_layer_crest_d"] = float(moving_layer_thickness(ds)[phase_snapshots(ds, 0.0, PERIODS[r["case"]])].mean())
    draw_figures(study, settings)
    findings = paper_findings(study)
    onsets = {seed: onset_range(study.scans[seed]) for seed in study.seeds}
    lines = [
        *report_header(settings),
        *runs_table(study),
        *onset_section(study, onsets),
        "## The paper's findings",
        "",
        *findings,
        "",
        *FIGURES_SECTION,
    ]
    report = output / "report.md"
    report.write_text("\n".join(lines))
    below, onset = onsets[1]
    summary = {
        "onset": onset, "below": below, "equation_1": thresholds.critical_steepness("initial", 0.05, 2.0, 2e-3),
        "onset_by_bed": {str(seed): {"below": b, "onset": o} for seed, (b, o) in onsets.items()},
        "findings": findings,
    }
    (output / "findings.json").write_text(json.dumps(summary, indent=2))
    for ds in [*study.data.values(), *study.tracks.values()]:
        ds.close()
    return report


PERIODS = {"oda1995-a": 2.0, "oda1995-b": 4.0}


class Study:
    """The runs of a reproduction, grouped as the report reads them."""

    def __init__(self, output: Path, every_bed: list[dict]):
        self.output = output
        self.every_bed = every_bed
        self.first_bed = [r for r in every_bed if r["bed_seed"] == 1]
        self.rows = [r for r in self.first_bed if r["steepness"] in STEEPNESS[r["case"]]]
        self.by_case = {preset: [r for r in self.rows if r["case"] == preset] for preset in STEEPNESS}
        self.seeds = sorted({r["bed_seed"] for r in every_bed if r["case"] == "oda1995-a"})
        self.scans = {seed: [r for r in every_bed if r["case"] == "oda1995-a" and r["bed_seed"] == seed] for seed in self.seeds}
        self.data: dict = {}
        self.tracks: dict = {}

    def row(self, preset: str, steepness: str) -> dict:
        return next(r for r in self.rows if r["case"] == preset and r["steepness"] == steepness)

    def regimes_at(self, steepness: str) -> list[str]:
        return [next(r["regime"] for r in self.scans[seed] if r["steepness"] == steepness) for seed in self.seeds]


def draw_figures(study: Study, settings: Settings) -> None:
    """Figs. 3–7 into ``figures/``; Fig. 6 from the tracked grains."""
    folder = study.output / "figures"
    folder.mkdir(exist_ok=True)
    a_runs = {f"H/L = {r['steepness']}": study.data[r["run"]] for r in study.by_case["oda1995-a"]}
    a_tracks = {f"H/L = {r['steepness']}": study.tracks[r["run"]] for r in study.by_case["oda1995-a"]}
    b_runs = {f"H/L = {r['steepness']}": study.data[r["run"]] for r in study.by_case["oda1995-b"]}
    period_a, period_b = PERIODS["oda1995-a"], PERIODS["oda1995-b"]
    figures.drag_figure(folder / "fig3_drag.png")
    steep = study.data[run_name("oda1995-a", "1/20")]
    times = [q * period_a * settings.periods for q in (0, 0.25, 0.5, 0.75, 1.0)]
    figures.snapshot_figure(folder / "fig4_snapshots.png", steep, times, title="case A, H/L = 1/20", period=period_a)
    figures.runs_snapshot_figure(folder / "fig5_steepness.png", a_runs, 0.75 * settings.periods, period_a)
    figures.trajectory_figure(folder / "fig6_trajectories.png", a_tracks)
    # under the crest (t/T = 0 mod 1): the forward stroke, when the moving layer is thickest
    figures.profile_figure(folder / "fig7_profiles.png", b_runs, phase=0.0, period=period_b)


def paper_findings(study: Study) -> list[str]:
    """One line per finding of the paper: reproduced or not, with the numbers that decide it."""
    findings = []

    def finding(claim: str, holds: bool, detail: str, why: str = ""):
        text = f"- **{claim}** — {'reproduced' if holds else 'not reproduced'}: {detail}"
        findings.append(text + (f" Why, most likely: {why}" if why and not holds else ""))

    def on_beds(steepness: str, wanted: str) -> tuple[bool, str]:
        found = study.regimes_at(steepness)
        hits = sum(regime == wanted for regime in found)
        return 2 * hits > len(found), f"'{wanted}' on {hits} of {len(found)} bed(s) ({', '.join(found)})"

    r = study.row("oda1995-a", "1/100")
    holds, beds_text = on_beds("1/100", "no motion")
    finding("No motion at H/L = 1/100 (case A).", holds,
            f"{beds_text}; on the first, {r['surface_moved_fraction']:.0%} of the surface grains left their pockets "
            f"(the surface dropped {r['compaction_d']:.2f} d as the fresh bed settled, which is not counted).",
            "the imposed free-stream velocity reaches the exposed top grains without a boundary layer, which the "
            "paper itself gives as the reason its threshold is low; a loosely perched grain on a small bed moves first.")
    r = study.row("oda1995-a", "1/60")
    holds, beds_text = on_beds("1/60", "initial motion")
    finding("Only surface grains move at 1/60 (initial motion).", holds,
            f"{beds_text}; on the first, {r['surface_moved_fraction']:.0%} of the surface grains left their pockets, dense moving layer {r['moving_layer_d']:.1f} d.",
            "the onset lies on the other side of 1/60 here (see the onset above); the regime criteria are stated under the table.")
    r = study.row("oda1995-a", "1/20")
    finding("Grains saltate at 1/20.", r["regime"] in ("saltation", "sheet flow", "suspension") or r["flight_share"] >= 0.5,
            f"regime '{r['regime']}'; {_share(r['flight_share'])} of the moving grains were in flight at the snapshots, "
            f"the highest rose {r['highest_jump_d']:.1f} d above where it started.",
            "most moving grains stay in contact between short hops (a flight share under a half); the paper "
            "judged saltation by eye from its snapshots, where a hop of a few grains shows.")
    rough = [(r["steepness"], trajectory_roughness(study.tracks[r["run"]])) for r in study.by_case["oda1995-a"] if r["run"] in study.tracks]
    rough = [(name, value) for name, value in rough if np.isfinite(value)]
    smoother = len(rough) >= 2 and rough[-1][1] < rough[0][1]
    finding("Smoother trajectories at larger H/L (Fig. 6).", smoother,
            "mean turning angle of the surface grain's path, tracked every "
            f"{TRACK_INTERVAL * 1e3:g} ms and walked in chords of 0.1 d: " + ", ".join(f"{v:.2f} rad at {n}" for n, v in rough) + ".",
            "collisions break the path of a grain at every steepness alike; the paper judged its Fig. 6 by eye.")
    b5 = study.data[run_name("oda1995-b", "5/100")]
    z, u = velocity_profile(b5, times=phase_snapshots(b5, 0.0, PERIODS["oda1995-b"]))
    shape = s_shaped(z, u)
    finding("S-shaped velocity profile at 5/100 (case B).", shape,
            ("two or more" if shape else "fewer than two") + " inflection points in the profile under the crest (Fig. 7).",
            "the profile is binned in 0.5 d over a few snapshots; noise or a uniform sheet can hide the inflections.")
    b_rows = study.by_case["oda1995-b"]
    heights = [r["lift_height_d"] for r in b_rows]
    finding("Grains rise 3–5 d, the paper's suspension height (case B, Fig. 7).", any(3.0 <= x <= 5.0 for x in heights),
            f"the grains that moved rose (90th percentile) {_lengths(heights)} above where they started at H/L = "
            f"{', '.join(r['steepness'] for r in b_rows)}; beside it the dense moving layer of the time-averaged profiles is "
            f"{_lengths(r['moving_layer_d'] for r in b_rows)}, and under the crest "
            f"{_lengths(r['moving_layer_crest_d'] for r in b_rows)}.",
            "the paper read its height off the profiles of Fig. 7; here it is each grain's highest rise, which a short run limits.")
    return findings


def _share(value: float) -> str:
    return f"{value:.0%}" if math.isfinite(value) else "–"


def _lengths(values) -> str:
    return ", ".join(f"{value:.1f} d" for value in values)


def report_header(settings: Settings) -> list[str]:
    every = "every grain step, as the paper" if settings.fluid_every == 1 else (
        f"every {settings.fluid_every} grain steps, not every step as in the paper: the water-column issue's speed target for running it every step is not met yet")
    return [
        f"**The fluid is stepped {every}.**",
        "",
        "# Reproduction of Oda, Shigematsu & Wada: bottom sediment moved by waves",
        "",
        f"wavebed, domain {settings.length * 100:g} cm × 10 cm, 6 grain layers, {settings.periods:g} wave period(s) per run. "
        + ("This is the **quick** variant: a shorter domain and half a period, for checking the pipeline, not the physics." if settings.length < 0.2 else ""),
        "",
    ]


def runs_table(study: Study) -> list[str]:
    lines = [
        "## Runs",
        "",
        "| case | H/L | H [cm] | û_b [cm/s] | Shields Ψ (laminar f_w) | regime | surface grains out of pockets | compaction [d] | dense moving layer / under the crest [d] | in flight | rise of the moved grains, 90 % / highest [d] | w_s/u* | net transport [mm²] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in study.first_bed:
        lines.append(
            f"| {r['case']} | {r['steepness']} | {r['height_m'] * 100:.2f} | {r['near_bed_velocity_m_s'] * 100:.1f} | {r['shields_laminar']:.4f} | "
            f"{r['regime']} | {r['surface_moved_fraction']:.0%} | {r['compaction_d']:.2f} | {r['moving_layer_d']:.1f} / {r['moving_layer_crest_d']:.1f} | "
            f"{_share(r['flight_share'])} | {r['lift_height_d']:.1f} / {r['highest_jump_d']:.1f} | {r['settling_ratio']:.2f} | {r['net_transport'] * 1e6:.2f} |"
        )
    return lines + ["", REGIME_NOTE, ""]


REGIME_NOTE = (
    "Regimes (`wavebed.analysis.runs.summarize`, docs/model.md): *no motion* under 1 % of the surface grains out of their "
    "pockets (0.5 d along the flow; Kramer 1935, Buffington 1999); *initial motion* under half; *bedload* half or more "
    "(Kramer's general movement), in contact; *saltation* most moving grains in flight (Bagnold 1941, van Rijn 1984); "
    "*sheet flow* a dense moving layer of 5 d or more up to the 8 % concentration level (Dohmen-Janssen et al. 2001), "
    "as δ_s/d ≈ 10 θ gives at the sheet-flow onset θ ≈ 0.5 (Wilson 1987, Sumer et al. 1996); *suspension* w_s/u* < 1 "
    "(Bagnold 1966) and a tenth of the moved grains more than 3 d up. The settling of the fresh bed (compaction) counts as none of these."
)


def onset_section(study: Study, onsets: dict) -> list[str]:
    equation_1 = thresholds.critical_steepness("initial", 0.05, 2.0, 2e-3)
    seeds = study.seeds
    return [
        "## Onset of motion (case A)",
        "",
        f"Case A's scan on {len(seeds)} realisation(s) of its bed (bed seeds {', '.join(map(str, seeds))}; the first is the one above):",
        "",
        "| H/L | " + " | ".join(f"bed {seed}" for seed in seeds) + " |",
        "| --- | " + " | ".join("---" for _ in seeds) + " |",
        *(f"| {steepness} | " + " | ".join(study.regimes_at(steepness)) + " |" for steepness in ONSET_SCAN),
        "",
        "- Simulated: motion starts " + "; ".join(f"{onset_text(*onsets[seed])} on bed {seed}" for seed in seeds) + ".",
        f"- Equation (1), table 1, initial motion: H/L = 1/{1 / equation_1:.1f} (MODEL.md §8: the formula's own value).",
        "- The paper: ≈ 1/60, read off its Fig. 1, with Ψ = 0.017 there — below the usual 0.04, which the paper explains by the "
        "imposed free-stream velocity reaching the grains without a boundary layer.",
        f"- Shields number at 1/60 here: {study.row('oda1995-a', '1/60')['shields_laminar']:.4f} (laminar f_w, the paper's convention); "
        f"Soulsby–Whitehouse critical value: {thresholds.soulsby_whitehouse_critical_shields(2e-3, 2.65):.3f} (½ f_w convention).",
        "",
    ]


FIGURES_SECTION = [
    "## Figures",
    "",
    "Fig. 3 — drag law as an equivalent Morison coefficient:  ",
    "![Fig. 3](figures/fig3_drag.png)",
    "",
    "Fig. 4 — case A, H/L = 1/20, over a period:  ",
    "![Fig. 4](figures/fig4_snapshots.png)",
    "",
    "Fig. 5 — case A, every steepness at t = 3T/4:  ",
    "![Fig. 5](figures/fig5_steepness.png)",
    "",
    f"Fig. 6 — trajectory of the surface grain from mid-domain, tracked every {TRACK_INTERVAL * 1e3:g} ms:  ",
    "![Fig. 6](figures/fig6_trajectories.png)",
    "",
    "Fig. 7 — case B, mean horizontal grain velocity against height:  ",
    "![Fig. 7](figures/fig7_profiles.png)",
    "",
]
