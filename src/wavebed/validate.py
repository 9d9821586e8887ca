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
* **Bedload in a quasi-2D flume**: Frey (2014), experiment 6, as Maurin et al. (2015) simulated
  it (the ``frey2014`` preset): 6 mm glass beads one bead wide down a 10 % slope. The
  time-averaged solid fraction and bead velocity profiles against the measured ones
  (``wavebed/data/frey2014_exp6.csv``), and the transport rate q = ∫ φ u dz.
* **Sheet flow in an oscillating water tunnel.** 2 mm quartz at θ_max = 0.5, 1 and 2, a 3D bed
  40 layers deep: the half-cycle transport against Ribberink (1998), Nielsen (1992) and
  Meyer-Peter–Müller, the sheet layer against Dohmen-Janssen et al.'s 13 θ d.

The quartz of the tunnel cases is modelled twice (``GRAIN_MODELS``): as smooth spheres, and as
spheres that resist rolling as sand does. Frey's glass beads are spheres; case A is the paper's.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from wavebed.bed import make_bed
from wavebed.config import Case, set_value
from wavebed.physics import thresholds, waves
from wavebed.presets import preset_case
from wavebed.output.table import Column, write_table
from wavebed.sweep import run_jobs, study_folder

ONSET_SHARE = 0.05
"""A run moves when at least this share of its surface grains leave their pockets in a period."""
CRITICAL_SHIELDS_SCATTER = (0.02, 0.08)
"""The spread of the measured thresholds around Soulsby & Whitehouse's curve, a factor 2 either
way (Soulsby 1997, *Dynamics of Marine Sands*, fig. 11), within which the onset is asked to lie."""


@dataclass(frozen=True)
class Settings:
    """What ``validate`` runs; ``quick()`` is a smaller variant for a first look and the tests."""

    length: float = 0.08
    periods: tuple[float, ...] = (2.0, 5.0)
    velocities: dict = field(default_factory=lambda: {2.0: (0.15, 0.2, 0.225, 0.25, 0.275, 0.3, 0.4), 5.0: (0.2, 0.25, 0.3, 0.35, 0.4, 0.5)})
    """U₁ [m/s] scanned at each period T [s]."""
    steepness: tuple[str, ...] = ("1/150", "1/100", "1/60", "1/40", "1/20")
    case_a_length: float = 0.1
    fluid_every: int = 10
    snapshots_per_period: int = 32
    flume_time: float = 20.0
    """Simulated seconds of the flume; its profiles are averaged over the second half."""
    flume_length: float = 0.6
    sheet_shields: tuple[float, ...] = (0.5, 1.0, 2.0)
    """θ_max (Swart, k_s = 2.5 d) of the sheet-flow runs in the tunnel."""
    sheet_period: float = 5.0
    sheet_layers: float = 40.0
    sheet_length: float = 0.02
    sheet_width: float | None = 0.01
    """A 3D bed 10 d × 5 d, periodic, over a random floor; None: plane grains (which slide as crystal layers)."""
    grains: tuple[str, ...] = ("spheres", "sand_like")
    """The grain models (``GRAIN_MODELS``) of the tunnel's quartz, onset and sheet flow, each over its own beds."""

    @classmethod
    def quick(cls) -> "Settings":
        return cls(
            length=0.04, periods=(2.0,), velocities={2.0: (0.15, 0.25, 0.4)}, steepness=("1/100", "1/40"), case_a_length=0.04,
            flume_time=2.0, flume_length=0.18, sheet_shields=(1.0,), sheet_period=1.0, sheet_layers=16.0, sheet_width=None,
        )


FLUME_DATA = "frey2014_exp6.csv"
FLUME_TRANSPORT_FACTOR = 2.0
"""The simulated transport rate is asked to be within this factor of the measured one (the band
within which bedload formulas are usually judged, e.g. Ribberink 1998)."""


def flume_data() -> dict[str, np.ndarray]:
    """Frey's (2014) measured profiles of experiment 6: z/d, solid fraction, bead velocity [m/s]."""
    from importlib.resources import files

    lines = [line for line in files("wavebed.data").joinpath(FLUME_DATA).read_text().splitlines() if line and not line.startswith("#")]
    table = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])  # below its header line
    return {"z_over_d": table[:, 0], "solid_fraction": table[:, 1], "particle_velocity": table[:, 2]}


def flume_case(settings: Settings) -> Case:
    case = preset_case("frey2014")
    case = set_value(case, "domain.length", settings.flume_length)
    case = set_value(case, "time.end_time", settings.flume_time)
    case = set_value(case, "output.formats", ["netcdf"])
    return set_value(case, "output.checkpoint.interval", settings.flume_time)


def _fraction(value: float) -> str:
    f = Fraction(value).limit_denominator(200)
    return f"{f.numerator}/{f.denominator}"


def swart_shields(velocity: float, period: float, case: Case) -> float:
    g = case.fluid
    return thresholds.shields_number(
        velocity, period, case.grains.diameter, case.grains.density / g.density, g.kinematic_viscosity,
        law="swart", convention="half", gravity=g.gravity,
    )


def tunnel_cases(settings: Settings, grains: str) -> dict[float, Case]:
    """One base case per period for one of ``GRAIN_MODELS``: the tunnel preset, two periods,
    NetCDF output only."""
    result = {}
    for period in settings.periods:
        case = set_value(tunnel_preset(grains), "domain.length", settings.length)
        case = set_value(case, "forcing.period", period)
        case = set_value(case, "coupling.fluid_every", settings.fluid_every)
        case = set_value(case, "time.end_time", 2 * period)
        case = set_value(case, "output.interval", period / settings.snapshots_per_period)
        case = set_value(case, "output.formats", ["netcdf"])
        case = set_value(case, "output.checkpoint.interval", 2 * period)
        result[period] = case
    return result


def case_a(settings: Settings) -> Case:
    case = preset_case("oda1995-a")
    case = set_value(case, "domain.length", settings.case_a_length)
    case = set_value(case, "coupling.fluid_every", settings.fluid_every)
    period = case.waves.period
    case = set_value(case, "time.end_time", 2 * period)
    case = set_value(case, "output.interval", period / settings.snapshots_per_period)
    case = set_value(case, "output.formats", ["netcdf"])
    return set_value(case, "output.checkpoint.interval", 2 * period)


def free_stream_for_shields(theta: float, period: float, case: Case) -> float:
    """U₁ [m/s] whose Shields number (Swart's f_w, ½ f_w U₁²) is ``theta``, by bisection (θ rises
    with U₁)."""
    low, high = 1.0e-3, 10.0
    for _ in range(80):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if swart_shields(middle, period, case) < theta else (low, middle)
    return round(0.5 * (low + high), 4)


GRAIN_MODELS = {
    "spheres": {},
    "sand_like": {"contact.rolling_friction": 0.4, "contact.rolling": "epsd"},
}
"""The grain models of the tunnel's quartz, as case keys over the tunnel preset's: smooth spheres,
and spheres that resist rolling as natural sand does. With μ_r = 0.4 (Ai et al.'s elastic–plastic spring) a
thick flowing layer of the preset's grains stops at 29.7–30.6° (``examples/angle_of_repose.py
--case``), against 18.4–19.4° without: natural sand's dynamic angle of repose is about 30°, between
the ~25° of rounded grains and the ~40° of angular ones (Kleinhans et al. 2011, J. Geophys. Res.
116, E11004). Spheres of this friction cannot go much higher: the constant-torque model saturates
at 26–28° (μ_r = 0.4–1), the spring reaches 30.6–31.6° at μ_r = 0.6."""


def sheet_flow_cases(settings: Settings) -> dict[str, tuple[Case, dict[float, Case]]]:
    """Per grain model of ``settings.grains``: the sheet-flow bed's case and one run per
    θ_max, the tunnel preset over a bed ``sheet_layers`` deep, two periods, 64 snapshots a period."""
    return {grains: _sheet_flow_cases(settings, grains) for grains in settings.grains}


def tunnel_preset(grains: str) -> Case:
    """The tunnel preset with the case keys of one of ``GRAIN_MODELS``."""
    case = preset_case("tunnel")
    for key, value in GRAIN_MODELS[grains].items():
        case = set_value(case, key, value)
    return case


def _sheet_flow_cases(settings: Settings, grains: str) -> tuple[Case, dict[float, Case]]:
    base = tunnel_preset(grains)
    period = settings.sheet_period
    base = set_value(base, "domain.length", settings.sheet_length)
    if settings.sheet_width is not None:
        base = set_value(set_value(base, "domain.width", settings.sheet_width), "bed.roughness", "random")
    base = set_value(base, "grains.layers", settings.sheet_layers)
    # room to place the grains loosely before they settle (a 3D box holds fewer a level)
    base = set_value(base, "domain.height", max(0.1, (0.5 if settings.sheet_width is not None else 0.3) * settings.sheet_layers / 40.0))
    base = set_value(base, "forcing.period", period)
    base = set_value(base, "coupling.fluid_every", settings.fluid_every)
    base = set_value(base, "time.end_time", 2 * period)
    base = set_value(base, "output.interval", period / 64)
    base = set_value(base, "output.formats", ["netcdf"])
    base = set_value(base, "output.checkpoint.interval", 2 * period)
    runs = {theta: set_value(base, "forcing.velocity_amplitude", free_stream_for_shields(theta, period, base)) for theta in settings.sheet_shields}
    return base, runs


def shared_bed(case: Case, path: Path) -> Path:
    """The bed file at ``path`` that every variant of ``case`` starts from (made once)."""
    case.bed.file = str(path)
    if not path.exists():
        make_bed(case, path)
    return path


def validate(output: Path, *, settings: Settings = Settings(), scheduler: str | None = None, workers: int | None = None, **options) -> Path:
    """Run the validation cases into ``output``; returns the report's path. ``options`` go to
    :func:`wavebed.sweep.run_jobs` (overwrite, resume, scheduler_timeout, progress)."""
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
        flume = flume_case(settings)
        bed = shared_bed(flume, output / "flume_bed.nc")
        sheet_runs = []  # (grain model, θ_max, case, bed file, output folder)
        for grains, (sheet_base, runs) in sheet_flow_cases(settings).items():
            bed_sheet = shared_bed(sheet_base, output / f"sheet_flow_{grains}_bed.nc")
            sheet_runs += [(grains, theta, case, bed_sheet, output / f"sheet_flow_{grains}_theta={theta:g}") for theta, case in runs.items()]
        # the longest runs (the highest θ) first, so that the others fill the workers around them
        jobs[:0] = [(case, bed_file, folder) for _, _, case, bed_file, folder in sorted(sheet_runs, key=lambda run: -run[1])]
        jobs.insert(len(sheet_runs), (flume, bed, output / "flume_frey2014_exp6"))
        run_jobs(jobs, scheduler=scheduler, workers=workers, **options)
        rows = [measure(kind, output / name, case, grains) for kind, grains, name, case in labels]
        write_table(output, rows, ROW_COLUMNS, title="wavebed validation of the water column",
                    summary="One row per validation run: onset of motion in a tunnel and under case A's waves.")
        measured = measure_flume(output / "flume_frey2014_exp6", flume)
        scalars = {key: value for key, value in measured.items() if isinstance(value, float)}
        (output / "flume.json").write_text(json.dumps(scalars, indent=2))
        sheet = [measure_sheet_flow(folder, case, theta, grains) for grains, theta, case, _, folder in sheet_runs]
        write_table(output, sheet, SHEET_COLUMNS, title="wavebed validation: sheet flow in a tunnel", stem="sheet_flow",
                    summary="One row per sheet-flow run: half-cycle transport beside Ribberink (1998), Nielsen (1992) and Meyer-Peter–Müller, and the sheet layer.")
        return write_report(output, rows, measured, sheet)


GRAINS_NOTE = (
    "Grains: `spheres`, smooth; `sand_like`, the same spheres with a rolling resistance that makes them stop flowing",
    "at about natural sand's dynamic angle of repose, 30° (`GRAIN_MODELS` in `wavebed.validate`).",
)
"""The report's lines on the grain models, under each table that has both."""
GRAINS_COLUMN = Column(None, "grain model of the run (GRAIN_MODELS): spheres, or sand_like (rolling resistance)")

ROW_COLUMNS = {
    "kind": Column(None, "validation case: tunnel or case_a"),
    "grains": GRAINS_COLUMN,
    "fluid": Column(None, "fluid discretisation (coupling.fluid)"),
    "surface_share": Column("1", "share of the surface grains that left their pockets after the first period"),
    "surface_share_first_period": Column("1", "share of the surface grains that left their pockets in the first period"),
    "surface_grains": Column("1", "number of surface grains"),
    "moves": Column("1", "flag: the surface share reaches the onset share"),
    "period_s": Column("s", "period of the forcing"),
    "steepness": Column(None, "wave steepness H/L (empty for the tunnel)"),
    "velocity_amplitude_m_s": Column("m s-1", "free-stream velocity amplitude"),
    "shields_swart": Column("1", "Shields number with Swart's friction factor"),
    "shields_simulated": Column("1", "largest bed Shields number of the column over the last period"),
}


def measure(kind: str, folder: Path, case: Case, grains: str) -> dict:
    """The numbers the report shows for one run of grain model ``grains``."""
    from wavebed.analysis.runs import bed_shear_stress, bed_surface, surface_motion
    from wavebed.output.netcdf import open_fluid, open_particles

    row = {"run": folder.name, "kind": kind, "grains": grains, "fluid": case.coupling.fluid}
    with open_particles(folder) as ds:
        period = case.forcing.period if kind == "tunnel" else case.waves.period
        share, count = surface_motion(ds, period)
        first_period, _ = surface_motion(ds, 0.0, end_time=period)
        surface = bed_surface(ds, int(np.searchsorted(ds.time.values, period - 1e-9)))
    row.update(surface_share=share, surface_share_first_period=first_period, surface_grains=count, moves=share >= ONSET_SHARE,
               period_s=period)
    g = case.fluid
    if kind == "tunnel":
        u1 = case.forcing.velocity_amplitude
        row["steepness"] = ""
    else:
        w = case.waves
        height = waves.wave_height(w.steepness, w.depth, w.period, g.gravity)
        u1 = waves.near_bed_velocity_amplitude(height, w.depth, w.period, g.gravity)
        row["steepness"] = _fraction(w.steepness)
    row["velocity_amplitude_m_s"] = u1
    row["shields_swart"] = swart_shields(u1, period, case)
    simulated = math.nan
    if case.coupling.fluid == "column":
        with open_fluid(folder) as fluid:
            last = fluid.time.values >= fluid.time.values[-1] - period + 1e-9
            tau = bed_shear_stress(fluid.isel(time=np.flatnonzero(last)), surface, g.density, g.kinematic_viscosity)
        simulated = float(np.abs(tau).max()) / ((case.grains.density - g.density) * g.gravity * case.grains.diameter)
    row["shields_simulated"] = simulated
    return row


def measure_flume(folder: Path, case: Case) -> dict:
    """The flume's time-averaged profiles over the second half, beside the data, and the
    transport rates q = ∫ φ u dz [m²/s] of both."""
    from wavebed.analysis.runs import grain_profiles
    from wavebed.output.netcdf import open_particles

    d = case.grains.diameter
    with open_particles(folder) as ds:
        z, fraction, velocity = grain_profiles(ds.load(), case.column.channel_width, start_time=0.5 * case.time.end_time)
    data = flume_data()
    simulated = float(np.nansum(fraction * np.nan_to_num(velocity)) * (z[1] - z[0]))
    measured = float(np.trapezoid(data["solid_fraction"] * data["particle_velocity"], data["z_over_d"] * d))

    def surface(z_over_d, phi):
        """The bed surface: the highest height where the solid fraction is still 0.25."""
        above = np.flatnonzero(phi >= 0.25)
        return float(z_over_d[above[-1]]) if above.size else math.nan

    return {
        "z_over_d": z / d, "solid_fraction": fraction, "particle_velocity": velocity, "data": data,
        "transport_simulated": simulated, "transport_measured": measured,
        "surface_simulated": surface(z / d, fraction), "surface_measured": surface(data["z_over_d"], data["solid_fraction"]),
        "time": case.time.end_time,
    }


SHEET_TRANSPORT_FACTOR = 2.0
"""The simulated half-cycle transport is asked to be within this factor of Ribberink's (1998) formula."""

SHEET_COLUMNS = {
    "grains": GRAINS_COLUMN,
    "theta_max": Column("1", "peak Shields number of the free stream (Swart's f_w, k_s = 2.5 d)"),
    "velocity_amplitude_m_s": Column("m s-1", "free-stream velocity amplitude"),
    "transport_positive_m2_s": Column("m2 s-1", "simulated mean transport rate over the positive half cycles of the last period"),
    "transport_negative_m2_s": Column("m2 s-1", "simulated mean transport rate over the negative half cycles of the last period"),
    "transport_net_m2_s": Column("m2 s-1", "simulated mean transport rate over the last period"),
    "ribberink1998_m2_s": Column("m2 s-1", "Ribberink (1998) mean rate over the positive half cycle"),
    "nielsen1992_m2_s": Column("m2 s-1", "Nielsen (1992) mean rate over the positive half cycle"),
    "meyer_peter_muller_m2_s": Column("m2 s-1", "Meyer-Peter & Mueller (1948), quasi-steady, mean rate over the positive half cycle"),
    "ratio_ribberink": Column("1", "simulated over Ribberink's positive half-cycle rate"),
    "sheet_layer_d": Column("1", "dense moving layer at the flow maxima of the last period, in grain diameters"),
    "dohmen_janssen_d": Column("1", "sheet-layer thickness 13 theta_max of Dohmen-Janssen et al. (2001), in grain diameters"),
    "moving_to_floor": Column("1", "flag: the moving layer reaches the bed's bottom layer (the bed slides over it)"),
}


def measure_sheet_flow(folder: Path, case: Case, theta: float, grains: str) -> dict:
    """Half-cycle transport of the last period, q(t) = Σ V_p u_p/(L W) over the mobile grains at
    each snapshot, beside the formulas under the same free stream; the dense moving layer at the
    flow maxima (±T/32 of the crest and of the trough, their mean) beside Dohmen-Janssen's δ_s."""
    from wavebed.analysis.runs import dense_moving_layer_bounds, domain_length, mobile, phase_snapshots, unit_width
    from wavebed.output.netcdf import open_particles
    from wavebed.physics import transport

    f, g = case.forcing, case.fluid
    d, s = case.grains.diameter, case.grains.density / g.density
    with open_particles(folder) as ds:
        ds = ds.load()
    m = mobile(ds)
    rate = (m.u.values * (np.pi * m.diameter.values**3 / 6.0)[None]).sum(axis=1) / (domain_length(ds) * unit_width(ds))
    t = ds.time.values
    last = t > t[-1] - f.period + 1e-9
    free_stream = f.velocity_amplitude * np.sin(2.0 * np.pi * t / f.period)
    positive, negative, net = transport.half_cycle_means(t[last], rate[last], free_stream[last])
    row = {"run": folder.name, "grains": grains, "theta_max": theta, "velocity_amplitude_m_s": f.velocity_amplitude,
           "transport_positive_m2_s": positive, "transport_negative_m2_s": negative, "transport_net_m2_s": net}
    for name in transport.transport_formulas.names():
        formula = transport.transport_rate(name, free_stream[last], f.velocity_amplitude, f.period, d, s, g.kinematic_viscosity, g.gravity)
        row[f"{name}_m2_s"] = transport.half_cycle_means(t[last], formula, free_stream[last])[0]
    row["ratio_ribberink"] = positive / row["ribberink1998_m2_s"]
    # the layer at each flow maximum of the last period (crest and trough apart: averaged
    # together, their opposite velocities would thin it)
    bounds = []
    for phase in (0.25, 0.75):
        maximum = phase_snapshots(ds, phase, f.period, 1 / 32)
        maximum = maximum[t[maximum] > t[-1] - f.period + 1e-9]
        bounds.append(dense_moving_layer_bounds(ds.isel(time=np.concatenate([[0], maximum]))))
    row["sheet_layer_d"] = float(np.mean([top - bottom if math.isfinite(bottom) else 0.0 for bottom, top in bounds]))
    row["dohmen_janssen_d"] = transport.sheet_layer_thickness(theta, d) / d
    # the layer reaches the floor when it starts within 1.5 d of the lowest grain's centre: only
    # the bottom layer, resting on the floor's roughness, is left still under it
    lowest = float(m.z.values[0].min()) / d
    row["moving_to_floor"] = any(math.isfinite(bottom) and bottom <= lowest + 1.5 for bottom, _ in bounds)
    return row


def onset(rows: list[dict], key: str) -> tuple[float, float]:
    """(largest ``key`` of a run that does not move below the first that moves, smallest ``key``
    of a run that moves); NaN where there is none."""
    moving = [r[key] for r in rows if r["moves"]]
    first = min(moving, default=math.nan)
    below = max((r[key] for r in rows if not r["moves"] and r[key] < first), default=math.nan)
    return below, first


def sheet_flow_section(sheet: list[dict], figures_dir: Path) -> list[str]:
    """The report's sheet-flow section: the table, a line per run, the figure."""
    from wavebed.analysis import figures

    lines = [
        "## Sheet flow in an oscillating water tunnel (2 mm quartz, sine free stream)",
        "",
        "Mean transport rate over the positive half cycles of the last period, q = Σ V_p u_p/(L W) over the grains,",
        "beside the quasi-steady formulas under the same free stream: Ribberink (1998; θ′ at k_s = d), Nielsen (1992;",
        "k_s = 2.5 d) and Meyer-Peter–Müller (θ at k_s = 2.5 d). Sheet layer: the dense moving layer (moving grains up",
        "to the 8 % concentration level) at the flow maxima, beside Dohmen-Janssen et al.'s (2001) δ_s ≈ 13 θ d.",
        *GRAINS_NOTE,
        "",
        "| grains | θ_max | U₁ [m/s] | q, + half [m²/s] | q, − half | Ribberink | Nielsen | MPM | q/Ribberink | δ_s sim [d] | 13 θ [d] | whole bed moves |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['grains']} | {r['theta_max']:g} | {r['velocity_amplitude_m_s']:.3f} | {r['transport_positive_m2_s']:.3g} | {r['transport_negative_m2_s']:.3g} | "
        f"{r['ribberink1998_m2_s']:.3g} | {r['nielsen1992_m2_s']:.3g} | {r['meyer_peter_muller_m2_s']:.3g} | {r['ratio_ribberink']:.2f} | "
        f"{r['sheet_layer_d']:.1f} | {r['dohmen_janssen_d']:.1f} | {'yes' if r['moving_to_floor'] else 'no'} |"
        for r in sheet
    ]
    lines.append("")
    for r in sheet:
        within = 1.0 / SHEET_TRANSPORT_FACTOR <= r["ratio_ribberink"] <= SHEET_TRANSPORT_FACTOR
        lines.append(f"- {r['grains']}, θ_max = {r['theta_max']:g}: transport {r['ratio_ribberink']:.2f} × Ribberink's, "
                     f"{'within' if within else 'outside'} a factor {SHEET_TRANSPORT_FACTOR:g}.")
    figures.sheet_flow_figure(figures_dir / "sheet_flow.png", sheet)
    return lines + ["", "![sheet flow](figures/sheet_flow.png)", ""]


def write_report(output: Path, rows: list[dict], flume: dict, sheet: list[dict]) -> Path:
    from wavebed.analysis import figures

    figures_dir = output / "figures"
    figures_dir.mkdir(exist_ok=True)
    tunnel = [r for r in rows if r["kind"] == "tunnel"]
    paper = [r for r in rows if r["kind"] == "case_a"]
    d, s = 2.0e-3, 2.65
    critical = thresholds.soulsby_whitehouse_critical_shields(d, s)
    lines = [
        "# wavebed validation: the water column",
        "",
        f"Surface grains: the mobile grains within 1 d of the highest; a run *moves* when at least {ONSET_SHARE:.0%} of them",
        "leave their pockets (move more than d/2) in the last period. θ: ½ f_w U₁²/((s − 1) g d), Swart's f_w at",
        "k_s = 2.5 d; θ_sim: the column's peak shear stress at the bed surface over the last period, as a Shields number.",
        "",
        "## Onset of motion in an oscillating water tunnel (2 mm quartz)",
        "",
        f"Soulsby & Whitehouse (1997): θ_cr = {critical:.3f}; measured thresholds scatter about a factor 2 around it",
        f"(the band {CRITICAL_SHIELDS_SCATTER[0]}–{CRITICAL_SHIELDS_SCATTER[1]} asked here).",
        "",
        *GRAINS_NOTE,
        "",
        "| grains | T [s] | U₁ [m/s] | θ (Swart) | θ_sim | surface grains | share that left | moves |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['grains']} | {r['period_s']:g} | {r['velocity_amplitude_m_s']:.3f} | {r['shields_swart']:.3f} | {r['shields_simulated']:.3f} | "
        f"{r['surface_grains']} | {r['surface_share']:.0%} | {'yes' if r['moves'] else 'no'} |"
        for r in tunnel
    ]
    lines.append("")
    for grains, period in dict.fromkeys((r["grains"], r["period_s"]) for r in tunnel):
        scan = [r for r in tunnel if r["grains"] == grains and r["period_s"] == period]
        below, first = onset(scan, "shields_swart")
        u_below, u_first = onset(scan, "velocity_amplitude_m_s")
        komar_miller = thresholds.komar_miller_threshold_velocity(d, period, s)
        inside = math.isfinite(first) and first >= CRITICAL_SHIELDS_SCATTER[0] and (
            not math.isfinite(below) or below <= CRITICAL_SHIELDS_SCATTER[1]
        )
        lines.append(
            f"- {grains}, T = {period:g} s: motion starts between U₁ = {u_below:.3f} and {u_first:.3f} m/s, θ = {below:.3f}–{first:.3f} "
            f"(Soulsby–Whitehouse {critical:.3f}; Komar–Miller's critical orbital velocity {komar_miller:.3f} m/s): "
            f"{'inside' if inside else 'outside'} the experimental scatter."
        )
    lines += [
        "",
        "## The paper's case A (h = 5 cm, T = 2 s): imposed wave against the water column",
        "",
        "The first period includes the fresh bed's compaction under the first waves (what `wavebed reproduce` counts);",
        "the onset is judged on the second.",
        "",
        "| H/L | U₁ [m/s] | θ (Swart) | mode | share that left, first period | second period | moves |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['steepness']} | {r['velocity_amplitude_m_s']:.3f} | {r['shields_swart']:.3f} | {r['fluid']} | "
        f"{r['surface_share_first_period']:.0%} | {r['surface_share']:.0%} | {'yes' if r['moves'] else 'no'} |"
        for r in sorted(paper, key=lambda r: (r["velocity_amplitude_m_s"], r["fluid"]))
    ]
    lines.append("")
    for fluid in ("in_bed", "column"):
        scan = [r for r in paper if r["fluid"] == fluid]
        below, first = onset(scan, "shields_swart")
        lines.append(f"- {fluid}: motion starts between θ = {below:.3f} and {first:.3f}.")
    figures.onset_figure(figures_dir / "onset.png", tunnel, paper, critical, ONSET_SHARE)
    lines += ["", "![onset](figures/onset.png)", ""]
    ratio = flume["transport_simulated"] / flume["transport_measured"]
    within = 1.0 / FLUME_TRANSPORT_FACTOR <= ratio <= FLUME_TRANSPORT_FACTOR
    lines += [
        "## Bedload in a quasi-2D flume: Frey (2014), experiment 6",
        "",
        "6 mm glass beads in a 6.5 mm wide channel, slope 10 %, flow depth 5.3 cm (the `frey2014` preset, as Maurin et al.",
        f"2015 set it up). {flume['time']:g} s simulated; profiles averaged over the second half.",
        "",
        "| | simulated | measured |",
        "| --- | --- | --- |",
        f"| transport rate q = ∫ φ u dz [m²/s] | {flume['transport_simulated']:.3g} | {flume['transport_measured']:.3g} |",
        f"| bed surface (highest φ ≥ 0.25) [d] | {flume['surface_simulated']:.2f} | {flume['surface_measured']:.2f} |",
        "",
        f"- Transport {ratio:.2f} × the measured rate: {'within' if within else 'outside'} a factor {FLUME_TRANSPORT_FACTOR:g}.",
        "",
        "![flume](figures/flume.png)",
        "",
    ]
    figures.flume_figure(figures_dir / "flume.png", flume)
    lines += sheet_flow_section(sheet, figures_dir)
    report = output / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
