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
    from wavebed.build import buoyant_gravity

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


def collapsed_pile_angle(rolling_friction: float, steps: int = 150000, dt: float = 1e-5) -> float:
    """The slope [°] of the free surface (the middle half of its height) of a block of 2 mm glass
    beads, 12 d wide and 30 d tall, released against a wall in a 4 d periodic strip over a random
    floor and left 1.5 s to come to rest."""
    import math

    from wavebed.bed import random_roughness
    from wavebed.dem.model import Box, ContactLaw, GranularModel, ParticleSet, Wall

    d, length, width = 2e-3, 0.12, 8e-3
    rng = np.random.default_rng(1)
    floor = random_roughness(length, d, width, rng)
    gx, gy, gz = np.meshgrid(np.arange(12), np.arange(3), np.arange(30), indexing="ij")
    block = np.stack([(gx.ravel() + 0.5) * 1.05 * d, (gy.ravel() + 0.5) * width / 3, d + (gz.ravel() + 0.5) * 1.05 * d], 1)
    block[:, :2] += rng.uniform(-0.02, 0.02, (len(block), 2)) * d
    position = np.concatenate([floor, block])
    fixed = np.concatenate([np.ones(len(floor), bool), np.zeros(len(block), bool)])
    law = ContactLaw(1000.0, 250.0, 0.02, 0.01, 0.5, rolling_friction=rolling_friction)
    walls = [Wall((0, 0, 0), (0, 0, 1.0)), Wall((0, 0, 0), (1.0, 0, 0)), Wall((length, 0, 0), (-1.0, 0, 0))]
    model = GranularModel(ParticleSet(position, np.full(len(position), d), 2500.0, fixed), law,
                          Box(length, False, walls, height=1.0, length_y=width), gravity=(0, 0, -9.81), skin=0.2 * d, motion="space")
    model.compute_forces(dt)
    model.step(dt, steps)
    x = model.positions()[~fixed]
    edges = np.arange(0.0, length, d)
    top = np.array([x[(x[:, 0] >= a) & (x[:, 0] < a + d), 2].max(initial=-0.5 * d) + 0.5 * d for a in edges])
    middle = (top > 0.25 * top[0]) & (top < 0.75 * top[0])
    return math.degrees(math.atan(-np.polyfit(edges[middle] + 0.5 * d, top[middle], 1)[0]))


@pytest.mark.slow
def test_rolling_resistance_steepens_a_pile_of_beads():
    """Spheres with sliding friction alone pile at low angles; rolling resistance, which real
    grains' shapes give, steepens the pile (Zhou, Wright, Yang, Xu & Yu 1999, Physica A 269, 536;
    Ai et al. 2011). Glass beads pile at 22–26° in experiments. Asked: the angle rises by 3° or more
    with μ_r = 0.1, and without rolling resistance stays below the beads' 22° (measured 15.6° and
    19.7°; this collapse's slope is a lower bound of the static angle of repose)."""
    without, with_rolling = collapsed_pile_angle(0.0), collapsed_pile_angle(0.1)
    assert 10.0 < without < 22.0
    assert with_rolling > without + 3.0
