"""Run analysis on synthetic outputs whose answers are known by construction."""

import math

import numpy as np
import pytest
import xarray as xr

from wavebed.analysis.runs import REGIMES, moving_layer_thickness, summarize, trajectory, transport, unwrapped_x, velocity_profile

D, L = 2e-3, 0.04


def synthetic(x, z, u=None, w=None, t=None, fixed=None):
    """A particle Dataset like particles.nc from unwrapped x and z arrays (time, particle)."""
    x, z = np.asarray(x, float), np.asarray(z, float)
    nt, n = x.shape
    t = np.arange(nt) * 0.1 if t is None else t
    u = np.zeros_like(x) if u is None else np.asarray(u, float)
    w = np.zeros_like(x) if w is None else np.asarray(w, float)
    fixed = np.zeros(n, "i1") if fixed is None else np.asarray(fixed, "i1")
    zeros = np.zeros_like(x)
    return xr.Dataset(
        {"x": (("time", "particle"), x % L), "image": (("time", "particle"), np.floor(x / L).astype("i4")),
         "y": (("time", "particle"), zeros), "z": (("time", "particle"), z),
         "u": (("time", "particle"), u), "w": (("time", "particle"), w), "diameter": (("particle",), np.full(n, D)),
         "fixed": (("particle",), fixed)},
        coords={"time": t}, attrs={"case": f"[domain]\nlength = {L}\n"},
    )


def test_unwrapping_follows_a_grain_across_the_periodic_boundary():
    x = np.array([[0.035], [0.039], [0.043], [0.047]])  # crosses x = L between the 2nd and 3rd
    ds = synthetic(x, np.full_like(x, 0.01))
    assert np.allclose(unwrapped_x(ds)[:, 0], x[:, 0])
    _, ex, ez = trajectory(ds, 0)
    assert ex[-1] == pytest.approx(0.012) and np.all(ez == 0)


def test_transport_counts_each_crossing_of_the_section_once():
    # three grains move +L/2 (from just left of mid-domain past it), one moves −L/2 back across
    start = np.array([0.019, 0.018, 0.017, 0.021])
    end = start + np.array([L / 2, L / 2, L / 2, -L / 2])
    x = np.stack([start, end])
    ds = synthetic(x, np.full_like(x, 0.01))
    _, rate, net = transport(ds)
    volume = math.pi * D**3 / 6
    assert net == pytest.approx((3 - 1) * volume / D)
    assert rate[0] == pytest.approx(net / 0.1)


def test_profile_and_moving_layer_of_a_sheared_layer():
    # 5 layers of 10 grains at z = (k + 0.5) d; the top 3 layers move at 0.05 m/s
    layers, per = 5, 10
    z = np.repeat((np.arange(layers) + 0.5) * D, per)[None, :].repeat(3, axis=0)
    x = np.tile(np.arange(per) * D + 1e-3, layers)[None, :].repeat(3, axis=0)
    u = np.where(z > 2 * D, 0.05, 0.0)
    ds = synthetic(x, z, u=u)
    centres, mean = velocity_profile(ds, bin_d=1.0)
    assert np.allclose(mean[:2], 0.0) and np.allclose(mean[2:5], 0.05)
    assert moving_layer_thickness(ds, bin_d=1.0)[0] == pytest.approx(3.0)


def test_regime_labels_follow_their_stated_criteria():
    per = 20
    z0 = np.repeat((np.arange(4) + 0.5) * D, per)
    x0 = np.tile(np.arange(per) * D + 1e-3, 4)
    still = synthetic(np.stack([x0, x0]), np.stack([z0, z0]))
    assert summarize(still).regime == "no motion"
    lifted = z0.copy()
    top = z0 > 3 * D
    lifted[top] += 5 * D  # the top layer jumps 5 d up (and moves fast)
    u = np.where(top, 0.2, 0.0)[None, :].repeat(2, axis=0)
    jumped = synthetic(np.stack([x0, x0 + np.where(top, 2 * D, 0)]), np.stack([z0, lifted]), u=u)
    summary = summarize(jumped)
    assert summary.surface_moved_fraction == pytest.approx(1.0)
    assert summary.highest_jump_d > 3
    assert summary.regime in REGIMES[1:]


def test_trajectory_roughness_is_zero_for_a_straight_path_and_grows_with_zigzags():
    from wavebed.analysis.runs import trajectory_roughness

    t = np.arange(10)
    straight = synthetic((0.01 + 1e-3 * t)[:, None], (0.01 + 0.5e-3 * t)[:, None])
    assert trajectory_roughness(straight, 0) == pytest.approx(0.0, abs=1e-12)
    zigzag = synthetic((0.01 + 1e-3 * t)[:, None], (0.01 + 1e-3 * (t % 2))[:, None])
    assert trajectory_roughness(zigzag, 0) == pytest.approx(math.pi / 2, rel=1e-9)
