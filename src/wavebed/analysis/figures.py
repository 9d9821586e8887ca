"""Figures drawn from the model's own laws (matplotlib, labelled with units).

Each figure imports matplotlib itself and selects the Agg backend before pyplot, so that reading
a run's numbers (``wavebed analyze`` without figures, the studies' tables) loads no plotting."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wavebed.physics.drag import equivalent_morison_coefficient
from wavebed.analysis.flow import stokes_layer
from wavebed.analysis.runs import case_values, phase_snapshots, trajectory, velocity_profile


def drag_figure(path: str | Path, law: str = "oda1995", porosities=(0.1, 0.2, 0.3, 0.5, 0.75),
                diameter: float = 2e-3, density: float = 1000.0, viscosity: float = 1e-3):
    """The paper's Fig. 3: the equivalent Morison coefficient C_D* = F/(½ρ(πd²/4)|Δu|²) of one
    grain against Re = ε ρ |Δu| d/μ, one curve per porosity, the single-sphere C_D dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reynolds = np.geomspace(0.1, 1e4, 200)
    figure, axes = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    for eps in porosities:
        axes.loglog(reynolds, equivalent_morison_coefficient(law, reynolds, eps, diameter, density, viscosity), label=f"ε = {eps:g}")
    # the law's own single-sphere limit, ε → 1
    single = equivalent_morison_coefficient(law, reynolds, 1.0 - 1e-9, diameter, density, viscosity)
    axes.loglog(reynolds, single, "k:", label="single sphere $C_D$")
    axes.set_xlabel("particle Reynolds number Re = ε ρ |Δu| d / μ [–]")
    axes.set_ylabel("equivalent drag coefficient $C_D^*$ [–]")
    axes.set_title(f"drag law '{law}' (d = {diameter * 1e3:g} mm)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return Path(path)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _is_3d(ds) -> bool:
    """A 3D bed's grains spread over y; a quasi-2D slice's all sit at y = 0."""
    return "y" in ds and bool(np.any(ds.y.values != 0.0))


def _grain_keys(axes, arrows, scale: float) -> None:
    """Right of a panel: which grains are fixed, and the arrow scale."""
    from matplotlib.patches import Patch

    axes.legend(handles=[Patch(facecolor="tab:orange", edgecolor="0.2", label="mobile grain"),
                         Patch(facecolor="0.6", edgecolor="0.2", label="fixed (roughness)")],
                loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, frameon=False)
    axes.quiverkey(arrows, 1.06, 0.2, scale, f"{scale:g} m/s", labelpos="E", coordinates="axes", fontproperties={"size": 7})


def _discs(axes, centres, sizes, colours):
    from matplotlib.collections import EllipseCollection

    axes.add_collection(EllipseCollection(sizes, sizes, 0, units="xy", offsets=centres, transOffset=axes.transData,
                                          facecolors=colours, edgecolors="0.2", linewidths=0.2))


def _side_view_axes(axes, ds, time_index: int, title: str, scale: float = 0.5):
    """Grains as discs in x–z (fixed ones grey) with velocity arrows (u, w), in cm; a key to each.
    A 3D bed shows the slab of grains whose centres lie within the largest diameter of mid-width."""
    x, z = ds.x.values[time_index] * 100, ds.z.values[time_index] * 100
    u, w = ds.u.values[time_index], ds.w.values[time_index]
    fixed = ds.fixed.values == 1
    sizes = ds.diameter.values * 100
    shown = np.ones(len(x), bool)
    if _is_3d(ds):
        y = ds.y.values[time_index] * 100
        middle = 0.5 * _extent(ds, "width", y, sizes)
        shown = np.abs(y - middle) < sizes.max()
        title = f"{title}\nside view: the slab |y − {middle:.2g} cm| < {sizes.max():.2g} cm".strip()
    _discs(axes, np.column_stack([x, z])[shown], sizes[shown], np.where(fixed, "0.6", "tab:orange")[shown])
    moving = shown & ~fixed
    # an arrow of 1 cm per `scale` m/s: quiver draws u / scale data units (cm)
    arrows = axes.quiver(x[moving], z[moving], u[moving], w[moving], angles="xy", scale_units="xy", scale=scale,
                         width=0.002, color="tab:blue")
    _grain_keys(axes, arrows, scale)
    axes.set_aspect("equal")
    axes.set_xlim(0, _extent(ds, "length", x, sizes))
    axes.set_ylim(-0.2, _drawn_height(ds))
    axes.set_title(title, fontsize=9, loc="left")
    axes.set_xlabel("x [cm]")
    axes.set_ylabel("z [cm]")


def _top_view_axes(axes, ds, time_index: int, title: str, scale: float = 0.5):
    """A 3D bed from above: every grain as a disc in x–y coloured by its height (the highest drawn
    last, so the surface shows), with the horizontal velocity (u, v) of the grains within one
    diameter of the highest, in cm, at the side view's arrow scale."""
    x, y, z = (ds[name].values[time_index] * 100 for name in ("x", "y", "z"))
    u, v = ds.u.values[time_index], ds.v.values[time_index]
    sizes = ds.diameter.values * 100
    from matplotlib.collections import EllipseCollection

    order = np.argsort(z)
    discs = EllipseCollection(sizes[order], sizes[order], 0, units="xy", offsets=np.column_stack([x, y])[order],
                              transOffset=axes.transData, cmap="viridis", edgecolors="0.15", linewidths=0.15)
    discs.set_array(z[order])
    axes.add_collection(discs)
    colourbar = axes.figure.colorbar(discs, ax=axes, fraction=0.04, pad=0.02)
    colourbar.set_label("grain centre z [cm]", fontsize=7)
    colourbar.ax.tick_params(labelsize=7)
    surface = (z >= z.max() - sizes.max()) & (ds.fixed.values == 0)
    axes.quiver(x[surface], y[surface], u[surface], v[surface], angles="xy", scale_units="xy", scale=scale,
                width=0.003, color="white")
    axes.set_aspect("equal")
    axes.set_xlim(0, _extent(ds, "length", x, sizes))
    axes.set_ylim(0, _extent(ds, "width", y, sizes))
    axes.set_title(f"{title}  top view".strip(), fontsize=9, loc="left")
    axes.set_xlabel("x [cm]; arrows: (u, v) of the top grains", fontsize=8)
    axes.set_ylabel("y [cm]")


def _extent(ds, key: str, centres: np.ndarray, sizes: np.ndarray) -> float:
    """The domain's ``length`` or ``width`` [cm] from the run's case, or, in a file without it,
    the farthest grain centre and a diameter."""
    value = case_values(ds).get("domain", {}).get(key)
    return float(value) * 100 if value else float(centres.max() + sizes.max())


def _drawn_height(ds) -> float:
    """The side view's top [cm]: the highest grain and two diameters, at least 3 cm."""
    d = float(ds.diameter.values.max()) * 100
    return max(3.0, float(ds.z.values.max()) * 100 + 2 * d)


def snapshot_layout(ds, panels: int, panel_height: float = 1.7) -> tuple[tuple[float, float], list[float]]:
    """A canvas [in] whose panels have the bed's aspect (its length over the height drawn), with
    room for the keys on the right, between 4 and 12 inches wide; and the width ratios of each
    row's panels: the side view alone, or a 3D bed's side view and top view."""
    sizes = ds.diameter.values * 100
    length = _extent(ds, "length", ds.x.values * 100, sizes)
    height = _drawn_height(ds) + 0.2
    ratios = [length / height]
    if _is_3d(ds):
        ratios.append(length / _extent(ds, "width", ds.y.values * 100, sizes))
    keys = 2.3 * len(ratios)
    # a tall 3D bed's row gets the height that keeps its top view readable
    row = panel_height if len(ratios) == 1 else max(panel_height, 2.4)
    width = min(12.0, max(4.0, row * sum(ratios) + keys))
    return (width, row * panels + 0.5 + (0.4 * panels if len(ratios) > 1 else 0.0)), ratios


def _snapshot_rows(ds, panels: int):
    """A figure with a row per snapshot: a side view, and a 3D bed's top view beside it."""
    plt = _pyplot()
    size, ratios = snapshot_layout(ds, panels)
    figure, axes = plt.subplots(panels, len(ratios), figsize=size, constrained_layout=True, squeeze=False,
                                gridspec_kw={"width_ratios": ratios})
    return plt, figure, axes


def _draw_snapshot(row, ds, index: int, title: str) -> None:
    _side_view_axes(row[0], ds, index, title)
    if len(row) > 1:
        _top_view_axes(row[1], ds, index, "")


def snapshot_figure(path, ds, times, *, title: str = "", period: float | None = None):
    """Grain positions with velocity vectors at the given times [s] (the paper's Figs. 4 and 5);
    a 3D bed as a side view of a slab and a top view. Arrows: 1 cm of arrow per 0.5 m/s."""
    plt, figure, axes = _snapshot_rows(ds, len(times))
    for row, t in zip(axes, times):
        index = int(np.argmin(np.abs(ds.time.values - t)))
        label = f"t = {ds.time.values[index]:.3f} s" + (f" = {ds.time.values[index] / period:.2f} T" if period else "")
        _draw_snapshot(row, ds, index, f"{title}  {label}".strip())
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return Path(path)


def runs_snapshot_figure(path, runs: dict[str, object], phase: float, period: float):
    """Several runs side by side at one phase t = phase × T (the paper's Fig. 5)."""
    plt, figure, axes = _snapshot_rows(next(iter(runs.values())), len(runs))
    for row, (label, ds) in zip(axes, runs.items()):
        index = int(np.argmin(np.abs(ds.time.values - phase * period)))
        _draw_snapshot(row, ds, index, f"{label}, t = {ds.time.values[index] / period:.2f} T")
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return Path(path)


def trajectory_figure(path, runs: dict[str, object]):
    """Trajectory (η_x, η_z) of the surface grain nearest mid-domain, one curve per run (Fig. 6)."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(6, 3.6), constrained_layout=True)
    for label, ds in runs.items():
        _, ex, ez = trajectory(ds)
        axes.plot(ex * 100, ez * 100, label=label)
    axes.set_xlabel("η_x [cm]")
    axes.set_ylabel("η_z [cm]")
    # a grain that hardly moved would get tick labels of five decimals, run into each other
    axes.ticklabel_format(style="sci", scilimits=(-2, 3), useMathText=True)
    axes.set_title("trajectory of a surface grain from mid-domain")
    axes.grid(alpha=0.3)
    axes.legend(fontsize=8)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return Path(path)


PROFILE_SHARE = 0.1
"""The share of the fullest bin's grain positions each bin of the drawn velocity profile holds at
least (in a packed bed every bin is about as full; above it, sparse bins merge)."""


def profile_figure(path, runs: dict[str, object], *, phase: float | None = None, period: float | None = None):
    """Vertical profile of the mean horizontal grain velocity, height in z/d (Fig. 7): a time
    average, or with ``phase`` and ``period`` a phase average over t/T = phase ± 1/16. Bins of
    0.5 d, merged upwards where they hold less than PROFILE_SHARE of the fullest bin's grain
    positions, so that a suspension's sparse grains show their mean."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(4.8, 4.2), constrained_layout=True)
    for label, ds in runs.items():
        times = phase_snapshots(ds, phase, period) if phase is not None else None
        z, u = velocity_profile(ds, times=times, min_share=PROFILE_SHARE)
        axes.plot(u * 100, z, marker=".", label=label)
    axes.axvline(0, color="0.5", lw=0.5)
    axes.set_xlabel("mean horizontal grain velocity [cm/s]")
    axes.set_ylabel("height z/d [–]")
    axes.set_title("grain velocity profile (" + (f"phase t/T = {phase:g}" if phase is not None else "time average") + ")")
    axes.grid(alpha=0.3)
    axes.legend(fontsize=8)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return Path(path)


def animation(path, ds, *, fps: int = 10, title: str = ""):
    """An animated GIF of a run's grains and velocity vectors, on the snapshots' canvas."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    plt = _pyplot()
    size, ratios = snapshot_layout(ds, 1)
    figure = plt.figure(figsize=size, constrained_layout=True)

    def draw(index):
        figure.clear()  # the panels and a 3D bed's colour bar, drawn anew each frame
        row = figure.subplots(1, len(ratios), squeeze=False, gridspec_kw={"width_ratios": ratios})[0]
        _draw_snapshot(row, ds, index, f"{title}  t = {ds.time.values[index]:.3f} s".strip())

    movie = FuncAnimation(figure, draw, frames=ds.sizes["time"])
    movie.save(path, writer=PillowWriter(fps=fps))
    plt.close(figure)
    return Path(path)


def onset_figure(path, tunnel: list[dict], paper: list[dict], critical: float, share: float) -> None:
    """The share of surface grains that left their pockets against the Shields number (Swart's
    f_w): the tunnel scans by grain model and period, and the paper's case A in both fluid modes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    grain_models = list(dict.fromkeys(r["grains"] for r in tunnel))
    for grains, line in zip(grain_models, ("o-", "s--", "^:")):
        for period in sorted({r["period_s"] for r in tunnel}):
            scan = sorted((r for r in tunnel if r["grains"] == grains and r["period_s"] == period), key=lambda r: r["shields_swart"])
            axes[0].plot([r["shields_swart"] for r in scan], [r["surface_share"] for r in scan], line, label=f"tunnel, {grains}, T = {period:g} s")
    for fluid, marker in (("in_bed", "s--"), ("column", "o-")):
        scan = sorted((r for r in paper if r["fluid"] == fluid), key=lambda r: r["shields_swart"])
        axes[1].plot([r["shields_swart"] for r in scan], [r["surface_share"] for r in scan], marker, label=f"case A, {fluid}")
    for ax, title in zip(axes, ("oscillating tunnel, 2 mm quartz", "the paper's case A, both modes")):
        ax.axvline(critical, color="k", lw=0.8, ls=":", label=f"Soulsby–Whitehouse θ_cr = {critical:.3f}")
        ax.axhline(share, color="grey", lw=0.8, ls="--", label=f"onset: {share:.0%} of the surface grains")
        ax.set_xscale("log")
        ax.set_xlabel("Shields number θ (½ f_w U₁², Swart's f_w)")
        ax.set_title(title)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("surface grains that left their pockets in a period")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def sweep_figure(path, rows: list[dict], key: str, *, critical: float, initial: float, general: float) -> Path:
    """What a sweep shows against the key it swept: the share of the surface grains that left
    their pockets and the share of all mobile grains that moved, against the Shields number of
    each run's free stream (Swart's f_w) when the sweep changes it, else against the key's value;
    with the regime thresholds of ``summarize`` and Soulsby–Whitehouse's critical θ. Where the
    surface share first crosses ``initial`` is the onset of motion; ``general`` is general motion."""
    plt = _pyplot()
    thetas = [r["shields_swart"] for r in rows]
    by_theta = all(np.isfinite(thetas)) and len(set(thetas)) > 1
    x = thetas if by_theta else [float(r[key]) for r in rows]
    order = np.argsort(x)
    figure, axes = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    for name, label, style in (("surface_moved_fraction", "surface grains out of their pockets", "o-"),
                               ("moved_fraction", "mobile grains that moved 0.5 d", "s--")):
        axes.plot(np.asarray(x)[order], np.asarray([r[name] for r in rows])[order], style, label=label)
    for r, value in zip(rows, x):
        axes.annotate(f"{key.split('.')[-1]} = {r[key]}", (value, r["surface_moved_fraction"]), fontsize=7,
                      textcoords="offset points", xytext=(4, 4))
    axes.axhline(initial, color="grey", lw=0.8, ls=":", label=f"initial motion: {initial:.0%} of the surface")
    axes.axhline(general, color="grey", lw=0.8, ls="--", label=f"general motion: {general:.0%}")
    if by_theta:
        axes.axvline(critical, color="k", lw=0.8, ls=":", label=f"Soulsby–Whitehouse θ_cr = {critical:.3f}")
        axes.set_xlabel("Shields number θ of the free stream (½ f_w U², Swart's f_w at k_s = 2.5 d)")
    else:
        axes.set_xlabel(key)
    axes.set_ylabel("share")
    axes.set_ylim(-0.03, 1.03)
    axes.set_title(f"sweep of {key}", fontsize=10)
    axes.grid(alpha=0.3)
    axes.legend(fontsize=7)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return Path(path)


def flume_figure(path, flumes: list[dict]) -> None:
    """Solid fraction, bead velocity and transport density against height, one row of panels per
    experiment: the simulation beside Frey's (2014) data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(flumes), 3, figsize=(11, 3.6 * len(flumes)), sharey="row", squeeze=False)
    for row, flume in zip(axes, flumes):
        data = flume["data"]
        panels = (
            (flume["solid_fraction"], data["solid_fraction"], "solid fraction φ"),
            (flume["particle_velocity"], data["particle_velocity"], "bead velocity ⟨u_p⟩ [m/s]"),
            (flume["solid_fraction"] * np.nan_to_num(flume["particle_velocity"]), data["solid_fraction"] * data["particle_velocity"],
             "transport density φ⟨u_p⟩ [m/s]"),
        )
        for ax, (simulated, measured, label) in zip(row, panels):
            ax.plot(measured, data["z_over_d"], "o", ms=3, color="k", label=f"Frey (2014), exp. {flume['experiment']}")
            ax.plot(simulated, flume["z_over_d"], "-", color="tab:blue", label="wavebed, water column")
            ax.set_xlabel(label)
            ax.grid(alpha=0.3)
        row[0].set_ylabel("height above the channel bottom z/d")
        row[0].set_ylim(max(0.0, data["z_over_d"].min() - 1.0), data["z_over_d"].max() + 1.0)
        row[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _log_limits(values, factor: float = 1.6) -> tuple[float, float]:
    """Log-axis limits a ``factor`` beyond the values, so one value or a narrow range is not
    lost on a default decade span."""
    values = np.asarray([v for v in values if np.isfinite(v) and v > 0])
    return float(values.min() / factor), float(values.max() * factor)


def sheet_flow_figure(path, sheet: list[dict]) -> None:
    """Half-cycle transport and sheet-layer thickness against θ_max: the simulated runs of each grain
    model beside the formulas (Ribberink 1998, Nielsen 1992, Meyer-Peter–Müller, SANTOSS 2013) and
    Dohmen-Janssen's 13 θ d. The legends sit below the panels, where they hide no point."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.2), constrained_layout=True)
    grain_models = list(dict.fromkeys(r["grains"] for r in sheet))
    for grains, colour in zip(grain_models, ("k", "tab:brown", "tab:purple")):
        rows = sorted((r for r in sheet if r["grains"] == grains), key=lambda r: r["theta_max"])
        theta = [r["theta_max"] for r in rows]
        axes[0].plot(theta, [r["transport_positive_m2_s"] for r in rows], "o", color=colour, label=f"wavebed, {grains}, + half cycle")
        axes[0].plot(theta, [-r["transport_negative_m2_s"] for r in rows], "s", mfc="none", color=colour, label=f"wavebed, {grains}, − half cycle")
        axes[1].plot(theta, [r["sheet_layer_d"] for r in rows], "o", color=colour, label=f"wavebed, {grains}, at the flow maxima")
    # the formulas depend on the free stream alone, the same for every grain model
    rows = sorted((r for r in sheet if r["grains"] == grain_models[0]), key=lambda r: r["theta_max"])
    theta = [r["theta_max"] for r in rows]
    formulas = (("ribberink1998_m2_s", "Ribberink (1998)"), ("nielsen1992_m2_s", "Nielsen (1992)"), ("meyer_peter_muller_m2_s", "Meyer-Peter–Müller"),
                ("santoss2013_m2_s", "SANTOSS (2013)"))
    for (key, label), marker in zip(formulas, ("^", "v", "D", "x")):
        axes[0].plot(theta, [r[key] for r in rows], "-", marker=marker, ms=5, label=label)
    axes[0].set_xlabel("θ_max (Swart's f_w, k_s = 2.5 d)")
    axes[0].set_ylabel("half-cycle mean transport q [m²/s]")
    axes[0].set_xscale("log")
    axes[0].set_yscale("log")
    axes[0].set_xlim(*_log_limits(theta))
    transports = [abs(r[k]) for r in sheet for k in ("transport_positive_m2_s", "transport_negative_m2_s", *(f for f, _ in formulas))]
    axes[0].set_ylim(*_log_limits(transports, 2.0))
    axes[1].plot(theta, [r["dohmen_janssen_d"] for r in rows], "-", marker=".", label="Dohmen-Janssen et al. (2001): 13 θ")
    axes[1].set_xlabel("θ_max")
    axes[1].set_ylabel("sheet-layer thickness δ_s / d")
    # a thickness starts from zero: one run or equal values would otherwise span ±4 %
    thickness = [r[k] for r in sheet for k in ("sheet_layer_d", "dohmen_janssen_d") if np.isfinite(r[k])]
    axes[1].set_ylim(0.0, 1.15 * max(thickness + [1.0]))
    axes[1].set_xscale("log")
    axes[1].set_xlim(*_log_limits(theta))
    from matplotlib.ticker import FormatStrFormatter, NullFormatter

    for ax in axes:
        # θ spans less than a decade: the runs' own values label the axis (every minor tick labelled crowds them)
        ax.set_xticks(sorted(set(theta)))
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def boundary_layer_figure(path, fluid, flow) -> Path:
    """A clear-water run's last period (``flow``, :func:`wavebed.analysis.flow.clear_water_flow`):
    velocity profiles u/U₁ at eight phases against the height above the bed in Stokes'
    δ = √(2ν/ω), and the bed shear stress over the period, each beside Stokes' laminar solution."""
    plt = _pyplot()
    omega, delta = 2.0 * math.pi / flow.period, flow.stokes_thickness
    last = flow.last_period
    time, t = fluid.time.values, fluid.time.values[flow.last_period]
    height = fluid.z.values - flow.bed_level
    shown = (height > 0.0) & (height < 6.0 * delta)
    figure, (profiles, shear) = plt.subplots(1, 2, figsize=(10, 4.6), constrained_layout=True)
    phases = np.arange(8) / 8.0
    for phase, colour in zip(phases, plt.get_cmap("twilight")(phases)):
        index = last[int(np.argmin(np.abs((t - t[0]) / flow.period - phase)))]
        exact = stokes_layer(height, time[index:index + 1], flow.free_stream_amplitude, flow.free_stream_phase, omega, flow.viscosity)[0]
        profiles.plot(fluid.u.values[index, shown, 0] / flow.free_stream_amplitude, height[shown] / delta, "-", color=colour,
                      label=f"t = {time[index]:.2f} s")
        profiles.plot(exact[shown] / flow.free_stream_amplitude, height[shown] / delta, "--", color=colour, lw=0.8)
    profiles.plot([], [], "k--", lw=0.8, label="Stokes (1851), laminar")
    profiles.set_xlabel("u / U₁ [–]")
    profiles.set_ylabel(f"height above the bed / δ [–] (δ = {delta * 1e3:.3g} mm)")
    profiles.set_title(f"velocity profiles, {flow.closure!r} closure", fontsize=10)
    profiles.grid(alpha=0.3)
    profiles.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    shear.plot(t, flow.bed_shear, "-", color="tab:blue", label="wavebed, bed shear stress")
    stokes_tau = flow.stokes_bed_shear_amplitude * np.sin(omega * t + flow.free_stream_phase + math.pi / 4.0)
    shear.plot(t, stokes_tau, "k--", lw=0.8, label="Stokes: √2 ρνU₁/δ sin(ωt + φ + 45°)")
    free = shear.twinx()
    free.plot(t, fluid.u.values[last, -1, 0], ":", color="0.5", label="free stream (column top)")
    free.set_ylabel("free stream U∞ [m/s]", color="0.4")
    shear.set_xlabel("t [s]")
    shear.set_ylabel("bed shear stress τ [Pa]")
    shear.set_title(f"bed shear: f_w = {flow.friction_factor:.3g} (Stokes {flow.stokes_friction_factor:.3g}), "
                    f"lead {flow.bed_shear_lead:.0f}° (Stokes 45°)", fontsize=10)
    shear.grid(alpha=0.3)
    handles = shear.get_legend_handles_labels()[0] + free.get_legend_handles_labels()[0]
    shear.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return Path(path)
