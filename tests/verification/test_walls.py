"""The side-wall friction laws of a narrow flume (wavebed.physics.walls) and the column's wall sink.

Each expected friction factor is computed here from its source, independently of the Warp code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
from wavebed.physics import walls
from wavebed.physics.forcing import steady, with_current

NU = 1.0e-6
RHO = 1000.0
WIDTH = 6.5e-3  # Frey's (2014) channel


def prandtl_smooth(re: float) -> float:
    """Prandtl's smooth-pipe law 1/√f = 2 log₁₀(Re √f) − 0.8 (Schlichting, eq. 20.30), its root."""
    return brentq(lambda f: 1.0 / math.sqrt(f) - 2.0 * math.log10(re * math.sqrt(f)) + 0.8, 1e-4, 1.0, xtol=1e-15)


def yade_wall_friction(speed: float, width: float, viscosity: float) -> float:
    """Yade's HydroForceEngine wall friction factor, transcribed from its C++ loop (Maurin et al.
    2015's flume; Yade 2023.02a, HydroForceEngine::fluidResolution): Re = |u| W/ν, the fixed point
    of f = (2 ln(Re √f) + 0.32)⁻² from 0.32⁻², tolerance 1e-3 relative, 100 iterations, else 0."""
    re = max(1e-10, abs(speed) * width / viscosity)
    previous, change, count = 0.32**-2, 1e10, 0
    while change >= 1e-3 and count < 100:
        count += 1
        f = (2.0 * math.log(re * math.sqrt(previous)) + 0.32) ** -2
        change = abs(f - previous) / previous
        previous = f
    return 0.0 if count == 100 else f


@pytest.mark.parametrize("reynolds", [10.0, 500.0, 2000.0])
def test_smooth_walls_give_plane_poiseuille_friction_when_laminar(reynolds):
    """Plane Poiseuille flow: τ_w = 6 μ U/W, so f = 8 τ_w/(ρU²) = 96/Re on D_h = 2W (Schlichting §5.2)."""
    speed = reynolds * NU / (2.0 * WIDTH)
    assert walls.evaluate("smooth", [speed], WIDTH)[0] == pytest.approx(96.0 / reynolds, rel=1e-12)


@pytest.mark.parametrize("reynolds", [3.0e3, 1.0e4, 1.0e5, 1.0e6])
def test_smooth_walls_follow_prandtls_law_and_blasius_when_turbulent(reynolds):
    """Turbulent: the root of Prandtl's law to 1e-5 (the code's 8 fixed-point steps), and within 3 % of Blasius's f = 0.316 Re^−¼
    (Schlichting eq. 20.12, measured for smooth pipes up to Re = 1e5)."""
    speed = reynolds * NU / (2.0 * WIDTH)
    f = walls.evaluate("smooth", [speed], WIDTH)[0]
    assert f == pytest.approx(prandtl_smooth(reynolds), rel=1e-5)
    if reynolds <= 1.0e5:
        assert f == pytest.approx(0.316 * reynolds**-0.25, rel=0.03)
    # turbulent walls rub harder than laminar flow would at the same Reynolds number
    assert f > 96.0 / reynolds


def test_hydroforceengine_law_is_yades_loop():
    """The peer's law to 1e-12 over the speeds of a flume's column, from the still bed (where the
    iteration does not converge and Yade takes f = 0) to the surface."""
    speeds = np.concatenate([[0.0], np.geomspace(1e-5, 2.0, 60)])
    expected = [yade_wall_friction(u, WIDTH, NU) for u in speeds]
    assert walls.evaluate("hydroforceengine", speeds, WIDTH) == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert 0.0 in expected  # the non-converged branch is exercised


def test_hydroforceengine_law_rubs_less_than_laminar_flow_at_flume_speeds():
    """Why it is the peer's model and not a wall law: at 0.5 m/s in Frey's channel its f, the root
    of 1/√f = 2 ln(Re √f) + 0.32 at Re = uW/ν (solved here by scipy, to the loop's 1e-3), is half
    the laminar 96/Re_2W = 0.0148, and a turbulent wall rubs harder than a laminar one (Yade's
    water surface runs at 0.66 m/s in the benchmark)."""
    re = 0.5 * WIDTH / NU
    root = brentq(lambda f: 1.0 / math.sqrt(f) - 2.0 * math.log(re * math.sqrt(f)) - 0.32, 1e-4, 0.1, xtol=1e-15)
    f = walls.evaluate("hydroforceengine", [0.5], WIDTH)[0]
    laminar = 96.0 * NU / (0.5 * 2.0 * WIDTH)
    assert f == pytest.approx(root, rel=1e-3)
    assert f < 0.6 * laminar < walls.evaluate("smooth", [0.5], WIDTH)[0]


@pytest.mark.parametrize("law", walls.side_wall_laws.names())
def test_the_column_balances_its_drive_by_the_wall_laws_friction(law):
    """Far above the floor of a flume the side walls alone balance the drive G:
    G = (2/W)(f(u)/8) u² (Darcy–Weisbach on both walls), solved here for u with the law's own
    source formula (Prandtl's law or Yade's loop). Laminar closure, so nothing else carries stress
    up there. Asked: 0.1 %."""
    drive = 0.5  # m/s²: u ≈ 0.3–0.6 m/s, turbulent on the walls
    friction = {"smooth": lambda u: prandtl_smooth(u * 2.0 * WIDTH / NU), "hydroforceengine": lambda u: yade_wall_friction(u, WIDTH, NU)}[law]
    expected = brentq(lambda u: 2.0 / WIDTH * friction(u) / 8.0 * u * u - drive, 0.05, 5.0, xtol=1e-12)
    faces = stretched_faces(0.05, 5.0e-4)
    forcing = with_current(steady(), pressure_gradient=-drive * RHO, density=RHO)
    model = ColumnModel(ColumnSettings(faces=tuple(faces), area=1.0, closure="laminar", channel_width=WIDTH, side_wall_friction=law), forcing)
    model.run(0.01, 3000)
    assert model.velocity()[-1] == pytest.approx(expected, rel=1e-3)
