"""3D beds (``domain.width``): random packings against the random close and loose packing
fractions, and a 3D run from its bed through the water column to output that restarts to the bit.

Expected values:
- monodisperse frictionless spheres poured into a random packing: random close packing,
  φ = 0.64 (Scott & Kilgour 1969, 0.637; Silbert, Ertaş, Grest, Halsey & Levine 2002, Phys. Rev.
  E 65, 031304: 0.639 at μ = 0). Tolerance ±0.02 for a 700-grain bed measured between 3 d above
  the floor and 2 d below its surface.
- frictional spheres (μ = tan 30°) pack looser, between random loose packing (0.55, Onoda &
  Liniger 1990, Phys. Rev. Lett. 64, 2727) and random close packing; Silbert et al. (2002) find
  about 0.59–0.60 at μ = 0.5.
- a polydisperse bed packs denser than a monodisperse one, the small grains filling the gaps of
  the large (e.g. Desmond & Weeks 2014, Phys. Rev. E 90, 022204).
"""

import numpy as np
import pytest

from conftest import cf_failures, small_case
from wavebed.analysis.repose import GLASS_BEADS_STOP_ANGLE
from wavebed.bed import bed_surface_height, initial_grains, make_bed, settle, solid_fraction
from wavebed.output.netcdf import open_particles
from wavebed.run import build_simulation, run_case

L = 0.016  # 8 d square, periodic in x and y


def bulk_fraction(tmp_path, *, friction=None, polydispersity=0.0):
    bed = {"kinetic_energy_tolerance": 1e-8, "roughness": "random"}
    if friction is not None:
        bed["settling_friction"] = friction
    case = small_case(tmp_path, domain={"length": L, "width": L, "height": 0.2}, grains={"count": None, "layers": 10, "polydispersity": polydispersity},
                      bed=bed, coupling={"mode": "none"})
    model = settle(case, initial_grains(case)).model
    d = case.grains.diameter
    surface = bed_surface_height(model.positions(), model.diameter, model.mobile, L, L)
    assert surface > 7 * d  # the bulk window below is at least two diameters tall
    return solid_fraction(model.positions(), model.diameter, model.mobile, L, 3 * d, surface - 2 * d, L)


@pytest.fixture(scope="module")
def fractions(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("packings")
    return {
        "frictionless": bulk_fraction(tmp, friction=0.0),
        "frictional": bulk_fraction(tmp),
        "polydisperse": bulk_fraction(tmp, polydispersity=0.3),
    }


def test_frictionless_spheres_pour_into_random_close_packing(fractions):
    assert fractions["frictionless"] == pytest.approx(0.64, abs=0.02)  # measured 0.644


def test_frictional_spheres_pack_between_random_loose_and_close_packing(fractions):
    assert 0.55 < fractions["frictional"] < 0.62  # measured 0.586
    assert fractions["frictional"] < fractions["frictionless"] - 0.03


def test_a_polydisperse_bed_packs_denser_than_a_monodisperse_one(fractions):
    assert fractions["polydisperse"] > fractions["frictional"] + 0.01  # measured 0.619 against 0.586


@pytest.fixture(scope="module")
def tunnel(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tunnel3d")
    case = small_case(tmp, domain={"length": 0.02, "width": 0.012, "height": 0.05}, grains={"count": None, "layers": 4},
                      bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0},
                      coupling={"fluid": "column"}, forcing={"kind": "tunnel", "velocity_amplitude": 0.6, "period": 0.5},
                      time={"end_time": 0.03})
    make_bed(case)
    return case


def test_a_3d_bed_runs_in_the_column_and_fills_its_width(tunnel, tmp_path):
    run_case(tunnel, tmp_path)
    with open_particles(tmp_path) as ds:
        mobile = ds.fixed.values == 0
        y = ds.y.values[:, mobile]
        assert y.min() >= 0.0 and y.max() < 0.012 and y.std() > 0.002  # spread over the width
        assert np.abs(ds.v.values).max() > 0.0  # they move in y too
        assert mobile.sum() == round(4 * 0.02 * 0.012 / 2e-3**2)
    assert cf_failures(tmp_path / "particles.nc") == []


def test_a_split_3d_run_equals_an_unsplit_one_bit_for_bit(tunnel, tmp_path):
    whole = run_case(tunnel, tmp_path / "whole")
    first = tunnel.model_copy(deep=True)
    first.time.end_time = 0.012
    run_case(first, tmp_path / "split")
    rest = build_simulation(tunnel, tmp_path / "split", restart=tmp_path / "split")
    rest.run()
    a, b = whole.model.state_dict(), rest.model.state_dict()
    for key in a:
        assert np.array_equal(a[key], b[key]), key


def test_a_3d_flume_keeps_its_grains_between_side_walls_that_drag_on_the_water(tmp_path):
    from wavebed.build import coupled_model
    from wavebed.bed import load_bed, model_from_bed
    from wavebed.config import buoyant_gravity

    width = 0.006  # three grains wide
    case = small_case(tmp_path, domain={"length": 0.02, "width": width, "periodic_y": False, "height": 0.05},
                      grains={"count": None, "layers": 4}, bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0},
                      coupling={"fluid": "column"}, forcing={"kind": "tunnel", "velocity_amplitude": 0.6, "period": 0.5},
                      time={"end_time": 0.03})
    make_bed(case)
    bed = load_bed(case.bed_path(), case)
    model = coupled_model(case, model_from_bed(case, bed, gravity=buoyant_gravity(case)), bed.surface_height)
    assert model.fluid.settings.channel_width == width  # the walls' friction on the water column
    assert not model.granular.box.periodic_y and len(model.granular.box.walls) == 3
    run_case(case, tmp_path / "out")
    with open_particles(tmp_path / "out") as ds:
        mobile = ds.fixed.values == 0
        y, r = ds.y.values[:, mobile], 0.5 * ds.diameter.values[mobile]
        # within the walls, but for the soft springs' overlap (measured at most 0.6 % of d)
        assert np.all(y >= r - 0.02 * 2e-3) and np.all(y <= width - r + 0.02 * 2e-3)


@pytest.fixture(scope="module")
def thick_layer():
    """A layer of 2 mm glass beads ~20 d deep, 10 d × 6 d periodic over a random floor of fixed
    beads, settled under vertical gravity, for each rolling resistance asked (restitution 0.64,
    sliding friction 0.5, glass on glass)."""
    from wavebed.analysis.repose import inclined_layer
    from wavebed.physics.contact import ContactLaw

    layers = {}

    def settled(rolling_friction: float, rolling: str = "constant"):
        if (rolling_friction, rolling) not in layers:
            law = ContactLaw(1000.0, 250.0, 0.02, 0.01, 0.5, rolling_friction=rolling_friction, rolling=rolling)
            layers[rolling_friction, rolling] = inclined_layer(law, 2e-3, 2500.0, dt=1e-5)
        return layers[rolling_friction, rolling]

    return settled


def flow_on_a_slope(thick_layer, rolling_friction: float, angle: float, rolling: str = "constant") -> tuple[float, float]:
    """(mean downslope velocity of the beads [m/s] after 0.2 s flowing at 28°, and after 0.5 s more
    at ``angle`` [°]): a layer that decelerates at ``angle`` stops there, as a heap's avalanches do."""
    return thick_layer(rolling_friction, rolling).flow(angle)


@pytest.mark.slow
def test_a_thick_layer_of_glass_beads_stops_near_their_angle_of_repose(thick_layer):
    """Spheres with sliding friction alone (μ = 0.5), flowing down a rough slope 20 d deep, must stop
    within 3° of the glass beads' 20.9° (GDR MiDi 2004; Jop et al. 2006): decelerate at 17.9°, keep
    flowing at 23.9°. Measured: the mean velocity goes 0.26 → 0.08 m/s at 17.9°, holds at 0.28 at
    20.9° and grows to 0.46 at 23.9°: the layer stops between 18° and 21°."""
    faster, slower = flow_on_a_slope(thick_layer, 0.0, GLASS_BEADS_STOP_ANGLE - 3.0)
    assert slower < 0.7 * faster
    faster, slower = flow_on_a_slope(thick_layer, 0.0, GLASS_BEADS_STOP_ANGLE + 3.0)
    assert slower > faster
    flowing, still_flowing = flow_on_a_slope(thick_layer, 0.0, GLASS_BEADS_STOP_ANGLE)
    assert still_flowing > 0.8 * flowing


@pytest.mark.slow
@pytest.mark.parametrize("rolling", ["constant", "epsd"])
def test_rolling_resistance_stops_the_layer_where_spheres_keep_flowing(thick_layer, rolling):
    """Rolling resistance, which real grains' shapes give, steepens the angle of repose (Zhou,
    Wright, Yang, Xu & Yu 1999, Physica A 269, 536; Ai et al. 2011): with μ_r = 0.1 the layer that
    spheres keep flowing at 20.9° stops there, and still flows at 24.9°: it stops between 21° and
    25°, 3–4° above the spheres. Measured, constant torque: 0.15 → 0.001 m/s and 0.15 → 0.145;
    elastic–plastic: 0.16 → 0.000 and 0.16 → 0.20."""
    flowing, stopped = flow_on_a_slope(thick_layer, 0.1, GLASS_BEADS_STOP_ANGLE, rolling)
    assert stopped < 0.05 * flowing
    flowing, still_flowing = flow_on_a_slope(thick_layer, 0.1, GLASS_BEADS_STOP_ANGLE + 4.0, rolling)
    assert still_flowing > 0.5 * flowing
