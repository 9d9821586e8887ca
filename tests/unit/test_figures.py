import pytest

from wavebed.physics.drag import drag_laws


@pytest.mark.parametrize("law", drag_laws.names())
def test_fig3_is_drawn_from_every_drag_law(tmp_path, law):
    from wavebed.analysis.figures import drag_figure

    path = drag_figure(tmp_path / f"fig3_{law}.png", law)
    assert path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
