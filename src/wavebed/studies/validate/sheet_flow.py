"""Sheet flow in an oscillating water tunnel: the half-cycle transport beside the practical formulas,
the sheet layer beside Dohmen-Janssen's, the report's section."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wavebed.analysis import figures
from wavebed.analysis.runs import (
    dense_moving_layer_bounds,
    domain_length,
    mobile,
    phase_snapshots,
    unit_width,
)
from wavebed.build.forcing import free_stream
from wavebed.config import Case
from wavebed.output.netcdf import open_particles
from wavebed.output.table import Column
from wavebed.physics import transport
from wavebed.studies.validate.onset import GRAINS_COLUMN, GRAINS_NOTE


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
    "santoss2013_m2_s": Column("m2 s-1", "SANTOSS (van der A et al. 2013), mean rate over the positive half cycle"),
    "ratio_ribberink": Column("1", "simulated over Ribberink's positive half-cycle rate"),
    "sheet_layer_d": Column("1", "dense moving layer at the flow maxima of the last period, in grain diameters"),
    "dohmen_janssen_d": Column("1", "sheet-layer thickness 13 theta_max of Dohmen-Janssen et al. (2001), in grain diameters"),
    "moving_to_floor": Column("1", "flag: the moving layer reaches the bed's bottom layer (the bed slides over it)"),
}


def measure_sheet_flow(folder: Path, case: Case, theta: float, grains: str) -> dict:
    """Half-cycle transport of the last period, q(t) = Σ V_p u_p/(L W) over the mobile grains at
    each snapshot, beside the formulas under the same free stream; the dense moving layer at the
    flow maxima (±T/32 of the crest and of the trough, their mean) beside Dohmen-Janssen's δ_s."""
    f, g = case.forcing, case.fluid
    d, s = case.grains.diameter, case.grains.density / g.density
    with open_particles(folder) as ds:
        ds = ds.load()
    m = mobile(ds)
    rate = (m.u.values * (np.pi * m.diameter.values**3 / 6.0)[None]).sum(axis=1) / (domain_length(ds) * unit_width(ds))
    t = ds.time.values
    last = t > t[-1] - f.period + 1e-9
    stream = free_stream(case)  # the one free stream the run felt, for the half cycles and the formulas alike
    velocity = stream.free_stream_at(t)
    positive, negative, net = transport.half_cycle_means(t[last], rate[last], velocity[last])
    row = {"run": folder.name, "grains": grains, "theta_max": theta, "velocity_amplitude_m_s": f.velocity_amplitude,
           "transport_positive_m2_s": positive, "transport_negative_m2_s": negative, "transport_net_m2_s": net}
    cycle = transport.WaveCycle.of(stream.free_stream_at, stream.period)
    sand = transport.Sand(d, s, g.kinematic_viscosity, g.gravity)
    for name in transport.transport_formulas.names():
        row[f"{name}_m2_s"] = transport.transport_formulas[name].net_transport(cycle, sand).crest_mean
    # no formula transport (a run cut short before the flow passes the threshold): no ratio
    row["ratio_ribberink"] = positive / row["ribberink1998_m2_s"] if row["ribberink1998_m2_s"] > 0.0 else math.nan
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


def sheet_flow_section(sheet: list[dict], figures_dir: Path, *, verdicts: bool = True) -> list[str]:
    """The report's sheet-flow section: the table, a line per run, the figure."""
    lines = [
        "## Sheet flow in an oscillating water tunnel (2 mm quartz, sine free stream)",
        "",
        "Mean transport rate over the positive half cycles of the last period, q = Σ V_p u_p/(L W) over the grains,",
        "beside the quasi-steady formulas under the same free stream: Ribberink (1998; θ′ at k_s = d), Nielsen (1992;",
        "k_s = 2.5 d) and Meyer-Peter–Müller (θ at k_s = 2.5 d). Sheet layer: the dense moving layer (moving grains up",
        "to the 8 % concentration level) at the flow maxima, beside Dohmen-Janssen et al.'s (2001) δ_s ≈ 13 θ d.",
        *GRAINS_NOTE,
        "",
        "| grains | θ_max | U₁ [m/s] | q, + half [m²/s] | q, − half | Ribberink | Nielsen | MPM | SANTOSS | q/Ribberink | δ_s sim [d] | 13 θ [d] | whole bed moves |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['grains']} | {r['theta_max']:g} | {r['velocity_amplitude_m_s']:.3f} | {r['transport_positive_m2_s']:.3g} | {r['transport_negative_m2_s']:.3g} | "
        f"{r['ribberink1998_m2_s']:.3g} | {r['nielsen1992_m2_s']:.3g} | {r['meyer_peter_muller_m2_s']:.3g} | {r['santoss2013_m2_s']:.3g} | {r['ratio_ribberink']:.2f} | "
        f"{r['sheet_layer_d']:.1f} | {r['dohmen_janssen_d']:.1f} | {'yes' if r['moving_to_floor'] else 'no'} |"
        for r in sheet
    ]
    lines.append("")
    for r in sheet:
        within = 1.0 / SHEET_TRANSPORT_FACTOR <= r["ratio_ribberink"] <= SHEET_TRANSPORT_FACTOR
        verdict = f", {'within' if within else 'outside'} a factor {SHEET_TRANSPORT_FACTOR:g}" if verdicts else ""
        lines.append(f"- {r['grains']}, θ_max = {r['theta_max']:g}: transport {r['ratio_ribberink']:.2f} × Ribberink's{verdict}.")
    figures.sheet_flow_figure(figures_dir / "sheet_flow.png", sheet)
    return lines + ["", "![sheet flow](figures/sheet_flow.png)", ""]
