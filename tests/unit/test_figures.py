import pytest

from wavebed.physics.drag import drag_laws


@pytest.mark.parametrize("law", drag_laws.names())
def test_fig3_is_drawn_from_every_drag_law(tmp_path, law):
    from wavebed.analysis.figures import drag_figure

    path = drag_figure(tmp_path / f"fig3_{law}.png", law)
    assert path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("length, expected_width", [(0.04, 4.0), (0.2, 12.0)])
def test_a_snapshot_canvas_follows_the_bed_s_aspect(length, expected_width):
    """A short bed is not stretched over a wide canvas, nor a long one squeezed: the panels take
    the bed's length over the height drawn, between 4 and 12 inches, with room for the keys."""
    import numpy as np
    import xarray as xr

    from wavebed.analysis.figures import snapshot_size

    x = np.linspace(0.0, length, 50)[None, :]
    ds = xr.Dataset({"x": (("time", "particle"), x), "z": (("time", "particle"), np.full_like(x, 0.01)),
                     "diameter": (("particle",), np.full(50, 2e-3))})
    width, height = snapshot_size(ds, 3)
    assert width == pytest.approx(expected_width, abs=0.6) and height == pytest.approx(3 * 1.7 + 0.5)
