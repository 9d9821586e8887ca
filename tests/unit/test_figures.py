"""Every figure the package draws, rendered from made-up inputs of the shapes its callers pass:
a PNG of the canvas asked for, labelled axes, and no text cut off at the canvas's edge."""

import numpy as np
import pytest
import xarray as xr

from wavebed.analysis import figures
from wavebed.physics.drag import drag_laws


@pytest.fixture
def drawn(monkeypatch):
    """The figures saved while the test runs, each checked as it is saved: its canvas, and the
    texts that lie outside it (a clipped label)."""
    from matplotlib.figure import Figure

    saved = []
    save = Figure.savefig

    def checked(figure, path, *args, **kwargs):
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        # what is drawn, ticks within the view limits only, in inches
        drawn_box = figure.get_tightbbox(renderer)
        width, height = figure.get_size_inches()
        inside = drawn_box.x0 > -0.02 and drawn_box.y0 > -0.02 and drawn_box.x1 < width + 0.02 and drawn_box.y1 < height + 0.02
        clipped = [] if inside else [f"the drawing spans {drawn_box.bounds} in of a {width:.2f} × {height:.2f} in canvas"]
        # a panel sharing its neighbour's y axis is labelled by it
        labels = [(axes.get_xlabel(), next((a.get_ylabel() for a in axes.get_shared_y_axes().get_siblings(axes) if a.get_ylabel()), ""))
                  for axes in figure.axes if axes.get_label() != "<colorbar>"]
        limits = [(axes.get_xlim(), axes.get_ylim()) for axes in figure.axes]
        saved.append({"size": tuple(figure.get_size_inches()), "clipped": clipped, "labels": labels, "limits": limits})
        return save(figure, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", checked)
    return saved


def _assert_readable(saved, width_range=(4.0, 12.0)):
    assert saved, "no figure was saved"
    for figure in saved:
        assert not figure["clipped"], f"text outside the canvas: {figure['clipped']}"
        assert all(x and y for x, y in figure["labels"]), f"an axis without a label: {figure['labels']}"
        assert width_range[0] <= figure["size"][0] <= width_range[1]


def _png(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    return width, height


def bed_snapshots(length=0.04, width=None, count=120, seed=0, times=(0.0, 0.5, 1.0)):
    """A run's particles.nc as open_particles gives it: fixed floor grains, a loose bed above."""
    rng = np.random.default_rng(seed)
    d = 2e-3
    floor = np.arange(0.5 * d, length, d)
    n_floor = len(floor) if width is None else len(floor) * int(width / d)
    x0 = np.concatenate([np.resize(floor, n_floor), rng.uniform(0, length, count)])
    y0 = np.zeros(n_floor + count) if width is None else np.concatenate([np.repeat(np.arange(0.5 * d, width, d), len(floor))[:n_floor],
                                                                          rng.uniform(0, width, count)])
    z0 = np.concatenate([np.zeros(n_floor), rng.uniform(d, 6 * d, count)])
    n = len(x0)
    shape = (len(times), n)

    def field(values):
        return (("time", "particle"), np.broadcast_to(values, shape).copy())

    return xr.Dataset({"x": field(x0), "y": field(y0), "z": field(z0), "u": field(rng.normal(0, 0.3, n)),
                       "v": field(rng.normal(0, 0.1, n) if width else np.zeros(n)), "w": field(rng.normal(0, 0.1, n)),
                       "diameter": (("particle",), np.full(n, d)), "fixed": (("particle",), (np.arange(n) < n_floor).astype(int))},
                      coords={"time": np.asarray(times)},
                      attrs={"case": f"[domain]\nlength = {length}\n" + (f"width = {width}\n" if width else "")})


@pytest.mark.parametrize("law", drag_laws.names())
def test_fig3_is_drawn_from_every_drag_law(tmp_path, law, drawn):
    path = figures.drag_figure(tmp_path / f"fig3_{law}.png", law)
    assert _png(path) == (660, 504)  # 5.5 × 4.2 in at 120 dpi
    _assert_readable(drawn)


@pytest.mark.parametrize("length, expected_width", [(0.04, 4.0), (0.2, 12.0)])
def test_a_snapshot_canvas_follows_the_bed_s_aspect(length, expected_width):
    """A short bed is not stretched over a wide canvas, nor a long one squeezed: the panels take
    the bed's length over the height drawn, between 4 and 12 inches, with room for the keys."""
    x = np.linspace(0.0, length, 50)[None, :]
    ds = xr.Dataset({"x": (("time", "particle"), x), "z": (("time", "particle"), np.full_like(x, 0.01)),
                     "diameter": (("particle",), np.full(50, 2e-3))})
    (width, height), ratios = figures.snapshot_layout(ds, 3)
    assert width == pytest.approx(expected_width, abs=0.6) and height == pytest.approx(3 * 1.7 + 0.5)
    assert ratios == [pytest.approx((length + 2e-3) / (3.0e-2 + 0.2e-2))]


@pytest.mark.parametrize("length, width", [(0.04, None), (0.2, None), (0.02, 0.01), (0.2, 0.1)],
                         ids=["slice", "slice-scaled", "3d", "3d-scaled"])
def test_snapshots_of_a_slice_and_of_a_3d_bed(tmp_path, drawn, length, width):
    """A slice is one side view a row; a 3D bed a side view of a slab and a top view, with a
    colour bar of height: two labelled panels and a colour bar a row."""
    ds = bed_snapshots(length, width)
    path = figures.snapshot_figure(tmp_path / "snapshots.png", ds, [0.0, 0.5, 1.0], title="a bed", period=1.0)
    _assert_readable(drawn)
    size = drawn[0]["size"]
    assert _png(path) == pytest.approx((size[0] * 110, size[1] * 110), abs=1)
    panels = 3 if width is None else 6
    assert len(drawn[0]["labels"]) == panels
    if width:
        assert {y for _, y in drawn[0]["labels"]} == {"z [cm]", "y [cm]"}


def test_runs_side_by_side_and_the_animation(tmp_path, drawn):
    runs = {"H/L = 1/20": bed_snapshots(seed=1), "H/L = 1/40": bed_snapshots(seed=2)}
    figures.runs_snapshot_figure(tmp_path / "fig5.png", runs, 0.5, 1.0)
    figures.animation(tmp_path / "animation.gif", bed_snapshots(0.02, 0.01), title="a 3D bed")
    assert (tmp_path / "animation.gif").read_bytes()[:6] == b"GIF89a"
    _assert_readable(drawn)


def test_trajectory_and_profile(tmp_path, drawn):
    ds = bed_snapshots(times=tuple(np.linspace(0.0, 1.0, 9)))
    moving = ds.fixed.values == 0
    ds["x"][:, moving] += 0.01 * np.sin(2 * np.pi * ds.time.values)[:, None]
    runs = {"tunnel, t = 0–1 s": ds}
    figures.trajectory_figure(tmp_path / "trajectory.png", runs)
    figures.profile_figure(tmp_path / "profile.png", runs)
    figures.profile_figure(tmp_path / "profile_phase.png", runs, phase=0.0, period=1.0)
    _assert_readable(drawn)
    assert len(drawn) == 3


def test_validation_figures(tmp_path, drawn):
    """The onset, sweep, flume and sheet-flow figures, with one run per grain model as the quick
    validation gives them."""
    from wavebed.presets import FREY_EXPERIMENTS
    from wavebed.studies.validate.flume import flume_data

    tunnel = [{"grains": g, "period_s": 5.0, "shields_swart": t, "surface_share": s}
              for g in ("plane", "sand-like") for t, s in ((0.02, 0.0), (0.05, 0.1), (0.1, 0.6))]
    paper = [{"fluid": f, "shields_swart": t, "surface_share": s} for f in ("in_bed", "column") for t, s in ((0.03, 0.0), (0.2, 0.4))]
    figures.onset_figure(tmp_path / "onset.png", tunnel, paper, 0.037, 0.05)
    rows = [{"shields_swart": t, "surface_moved_fraction": s, "moved_fraction": s / 2, "forcing.velocity_amplitude": u}
            for t, s, u in ((0.02, 0.0, 0.3), (0.05, 0.2, 0.5), (0.1, 0.7, 0.7))]
    figures.sweep_figure(tmp_path / "sweep.png", rows, "forcing.velocity_amplitude", critical=0.037, initial=0.01, general=0.5)
    flumes = [{"experiment": n, "data": flume_data(n), "z_over_d": flume_data(n)["z_over_d"], "solid_fraction": flume_data(n)["solid_fraction"] * 0.9,
               "particle_velocity": flume_data(n)["particle_velocity"] * 1.1} for n in FREY_EXPERIMENTS]
    figures.flume_figure(tmp_path / "flume.png", flumes)
    sheet = [{"grains": g, "theta_max": 1.0, "transport_positive_m2_s": 2e-5, "transport_negative_m2_s": -1.8e-5,
              "sheet_layer_d": 12.0, "dohmen_janssen_d": 13.0, "ribberink1998_m2_s": 1.5e-5, "nielsen1992_m2_s": 1.7e-5,
              "meyer_peter_muller_m2_s": 2.2e-5, "santoss2013_m2_s": 1.6e-5} for g in ("plane", "sand-like")]
    figures.sheet_flow_figure(tmp_path / "sheet_flow.png", sheet)
    _assert_readable(drawn)
    assert len(drawn) == 4


def test_one_theta_of_sheet_flow_sits_mid_axis(tmp_path, drawn):
    """The quick validation's single θ: the log axis spans it (not 0.1–10 by default), the
    thickness axis starts at zero (not ±4 % of one value)."""

    sheet = [{"grains": "plane", "theta_max": 1.0, "transport_positive_m2_s": 2e-5, "transport_negative_m2_s": -1.8e-5,
              "sheet_layer_d": 12.0, "dohmen_janssen_d": 12.0, "ribberink1998_m2_s": 1.5e-5, "nielsen1992_m2_s": 1.7e-5,
              "meyer_peter_muller_m2_s": 2.2e-5, "santoss2013_m2_s": 1.6e-5}]
    figures.sheet_flow_figure(tmp_path / "sheet_flow.png", sheet)
    (x0, y0), (x1, y1) = drawn[0]["limits"]
    assert x0[0] == pytest.approx(1 / 1.6) and x0[1] == pytest.approx(1.6)
    assert y1[0] == 0.0 and y1[1] == pytest.approx(1.15 * 12.0)
    _assert_readable(drawn)
