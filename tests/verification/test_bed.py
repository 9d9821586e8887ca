"""A settled bed: at rest, small overlaps, a random 2D packing density; its file round-trips."""

import math

import numpy as np
import pytest

from conftest import cf_failures, small_case
from wavebed.bed import bed_surface_height, initial_grains, load_bed, make_bed, model_from_bed, roughness_hemispheres, solid_fraction
from wavebed.config import buoyant_gravity
from wavebed.config import set_value
from wavebed.dem.bodies import close_pairs
from wavebed.errors import InitialStateError, WavebedError


@pytest.fixture(scope="module")
def settled(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bed")
    case = small_case(tmp, domain={"length": 0.06, "height": 0.04}, grains={"count": None, "layers": 6})
    path, result = make_bed(case)
    return case, path, result


def test_initial_placement_does_not_overlap_and_is_reproducible(tmp_path):
    case = small_case(tmp_path)
    a, b = initial_grains(case), initial_grains(case)
    assert np.array_equal(a.position, b.position)
    mobile = ~a.fixed
    pairs = close_pairs(a.position, 0.5 * a.diameter, _box(case), 0.0)
    assert not any(mobile[i] or mobile[j] for i, j in pairs)
    assert mobile.sum() == 60 and a.fixed.sum() == 20


def _tutorial_sieve_case():
    """docs/tutorial-3d.md's sieve recipe on its preset: 0.5–4 mm by mass, 40 layers, dt 2 µs."""
    from wavebed.config import case_from_dict
    from wavebed.presets import preset_case

    data = preset_case("tunnel-3d").model_dump(mode="json", exclude_none=True)
    data["grains"].pop("diameter")
    data["grains"].update(distribution="sieve", sieve_curve=[[0.5e-3, 0], [1.0e-3, 20], [2.0e-3, 60], [4.0e-3, 100]], layers=40)
    data["time"]["dt"] = 2.0e-6
    return case_from_dict(data, "tutorial-3d's sieve recipe")


def test_a_broad_sieve_curve_packs_its_levels_within_the_preset_s_height():
    """Small grains share the sites of a lattice sized for the largest (k per axis where k of them
    fit, each still placement_spacing × d wide): the tutorial's 0.5–4 mm sand, 2,800 grains,
    starts below a quarter of the 0.5 m tunnel, where one grain a site needed 6 m; none overlap."""
    from wavebed.bed import lattice_sites_needed

    case = _tutorial_sieve_case()
    particles = initial_grains(case)
    mobile = ~particles.fixed
    assert mobile.sum() == case.grains.number(case.domain.length, case.domain.width)
    assert particles.position[mobile, 2].max() < 0.25 * case.domain.height
    pairs = close_pairs(particles.position, 0.5 * particles.diameter, _box(case), 0.0)
    assert not any(mobile[i] or mobile[j] for i, j in pairs)
    # the sizes drawn are the curve's, only reordered onto the lattice
    drawn = case.grains.sample(int(mobile.sum()), np.random.default_rng(case.bed.seed))
    assert np.array_equal(np.sort(particles.diameter[mobile]), np.sort(drawn))
    # grains of one size are each alone in a site: the plain lattice
    one_size = np.full(500, 2e-3)
    assert lattice_sites_needed(one_size, np.array([2.7e-3, 2.9e-3, 2.6e-3]), 1.3) == 500
    assert lattice_sites_needed(np.full(8, 1e-3), np.array([2.7e-3, 2.9e-3, 2.65e-3]), 1.3) == 1  # 2 × 2 × 2 in one site


def _box(case):
    from wavebed.build import box

    return box(case.domain)


def test_hemispheres_are_dense_and_periodic():
    x = roughness_hemispheres(0.2, 2e-3)[:, 0]
    assert len(x) == 100
    assert np.allclose(np.diff(x), 2e-3) and x[0] + 0.2 - x[-1] == pytest.approx(2e-3)


@pytest.mark.parametrize("width", [None, 0.012])
def test_stepped_floor_holds_frey_s_twelve_levels(width):
    # Frey (2014) / Maurin et al. (2015): beads one per d along the floor, glued at random heights
    # in steps of d/12 over 11/12 d around the mean: the hemispheres' places, 12 levels
    from wavebed.bed import stepped_roughness

    d = 6e-3
    floor = stepped_roughness(0.6, d, width, np.random.default_rng(3))
    places = roughness_hemispheres(0.6, d, width)
    assert floor[:, :2] == pytest.approx(places[:, :2])
    levels = floor[:, 2] / (d / 12.0) + 5.5  # 0 … 11
    assert np.allclose(levels, np.round(levels)) and levels.min() >= 0 and levels.max() <= 11
    assert len(np.unique(np.round(levels))) == 12  # 100 or more beads reach every level


def test_settled_bed_is_static(settled):
    case, path, result = settled
    model = result.model
    mobile = model.mobile
    # at rest: the kinetic energy criterion held, and no grain moves faster than 1 mm/s
    assert result.kinetic_energy_ratio < case.bed.kinetic_energy_tolerance
    assert np.linalg.norm(model.velocities()[mobile], axis=1).max() < 1e-3
    # overlaps stay below 1 % of d: order m g' × layers / k_n = 0.2 % of d here
    assert model.overlaps().max() < 0.01


def test_settled_bed_has_a_random_2d_packing_fraction(settled):
    # Monodisperse discs deposited under gravity pack between random close packing,
    # φ ≈ 0.82–0.84 (Berryman 1983, Phys. Rev. A 27, 1053: φ_rcp(2D) = 0.82 ± 0.02) and the
    # hexagonal crystal they partly order into, π/(2√3) = 0.9069; friction lowers it towards
    # random loose packing, ≈ 0.77 for frictional discs (Silbert 2010, Soft Matter 6, 2918).
    # Measured in the interior (1.5 d above the roughness, 1.5 d below the surface).
    case, path, result = settled
    model = result.model
    d = case.grains.diameter
    x = model.positions()
    surface = bed_surface_height(x, model.diameter, model.mobile, model.box.length_x)
    assert 5.0 < surface / d < 7.5  # six layers, as MODEL.md §6 (surface at z/d ≈ 5–6 above the hemispheres)
    phi = solid_fraction(x, model.diameter, model.mobile, model.box.length_x, 1.5 * d, surface - 1.5 * d)
    assert 0.75 < phi < math.pi / (2 * math.sqrt(3))


def test_solid_fraction_of_a_hexagonal_packing_is_exact():
    d, n = 1.0, 40
    rows = []
    for k in range(n):
        x = (np.arange(n) + 0.5 * (k % 2)) * d
        rows.append(np.stack([x, np.zeros(n), np.full(n, k * d * math.sqrt(3) / 2)], axis=1))
    position = np.concatenate(rows)
    phi = solid_fraction(position, np.full(len(position), d), np.ones(len(position), bool), n * d, 5.0, 25.0)
    assert phi == pytest.approx(math.pi / (2 * math.sqrt(3)), rel=2e-3)


def test_bed_file_round_trips_with_its_contact_springs(settled):
    case, path, result = settled
    bed = load_bed(path, case)
    assert np.array_equal(bed.particles.position, result.model.positions())
    model = model_from_bed(case, bed, gravity=buoyant_gravity(case))
    i0, j0, h0 = result.model.contacts()
    i1, j1, h1 = model.contacts()
    assert len(i0) > 0
    assert set(zip(i0, j0)) == set(zip(i1, j1))
    assert np.array_equal(h0[np.lexsort((j0, i0))], h1[np.lexsort((j1, i1))])


def test_a_bed_settled_with_rolling_springs_keeps_them_in_its_file(tmp_path):
    # the elastic–plastic rolling model holds resting grains with a spring per contact: a bed
    # file must carry those springs too, or a loaded bed would first creep into them again
    case = small_case(tmp_path, domain={"length": 0.03, "height": 0.03}, grains={"count": None, "layers": 3},
                      contact={"rolling_friction": 0.1, "rolling": "epsd"})
    path, result = make_bed(case)
    model = model_from_bed(case, load_bed(path, case), gravity=buoyant_gravity(case))
    i0, j0, m0 = result.model.contacts(rolling=True)
    i1, j1, m1 = model.contacts(rolling=True)
    assert len(i0) > 0 and set(zip(i0, j0)) == set(zip(i1, j1))
    assert np.array_equal(m0[np.lexsort((j0, i0))], m1[np.lexsort((j1, i1))])
    assert np.array_equal(result.model.wall_rolling_history.numpy(), model.wall_rolling_history.numpy())
    assert cf_failures(path) == []  # the rolling springs' variables are CF too


@pytest.mark.parametrize("width, tiles, grains", [(None, [3, 1], {"count": None, "layers": 3}), (0.032, [2, 2], {"count": None, "layers": 3}),
                                                  (0.032, [2, 2], {"count": 1200, "layers": None})], ids=["plane", "3D", "3D by count"])
def test_a_tiled_bed_is_its_settled_tile_repeated_and_stays_at_rest(tmp_path, width, tiles, grains):
    # one tile settled, then repeated with its springs: the copies meet as the tile met its own
    # periodic images, so the large bed is as static as the tile
    from wavebed.bed import tile_case

    sections = {"domain": {"length": 0.048, "width": width, "height": 0.03}, "grains": grains,
                "bed": {"tiles": tiles, "roughness": "random"}, "coupling": {"mode": "none"}}
    if width is None:
        sections["domain"].pop("width")
        sections["bed"]["roughness"] = "hemispheres"
    case = small_case(tmp_path, **sections)
    path, result = make_bed(case)
    tile = tile_case(case)
    small_path, small = make_bed(tile, tmp_path / "tile.nc")
    copies = tiles[0] * tiles[1]
    model = model_from_bed(case, load_bed(path, case), gravity=buoyant_gravity(case))
    assert model.count == copies * small.model.count and model.mobile.sum() == copies * small.model.mobile.sum()
    assert len(model.contacts()[0]) == copies * len(small.model.contacts()[0])  # every spring found its pair
    # the last tile is the first shifted by whole tiles
    x, x0 = model.positions()[model.mobile], small.model.positions()[small.model.mobile]
    shift = np.array([(tiles[0] - 1) * tile.domain.length, (tiles[1] - 1) * (tile.domain.width or 0.0), 0.0])
    assert np.allclose(x[-len(x0):], x0 + shift, rtol=0, atol=1e-15)
    model.compute_forces(case.time.dt)
    model.step(case.time.dt, 2000)
    assert np.linalg.norm(model.velocities()[model.mobile], axis=1).max() < 1e-3  # at rest, as test_settled_bed_is_static asks


def test_bed_made_for_another_case_is_refused(settled):
    case, path, _ = settled
    other = set_value(case, "grains.density", 2500.0)
    with pytest.raises(WavebedError, match=r"made for another case \(differs in: grains.density\)"):
        load_bed(path, other)


def test_a_bed_from_before_a_key_existed_is_taken_while_the_key_keeps_its_default(settled, tmp_path):
    # a later version adds a key whose default keeps the old behaviour: the user's bed files stay
    # good until the key is set to something else
    import json

    import xarray as xr

    case, path, _ = settled
    with xr.open_dataset(path) as ds:
        older = ds.load()
    made_for = json.loads(older.attrs["case"])
    del made_for["contact"]["rolling"]
    older.attrs.update(case=json.dumps(made_for), fingerprint="0123456789abcdef")
    older.to_netcdf(tmp_path / "older.nc")
    assert load_bed(tmp_path / "older.nc", case).particles.count == len(older.diameter)
    with pytest.raises(WavebedError, match=r"differs in: contact.rolling, contact.rolling_friction\)"):
        load_bed(tmp_path / "older.nc", set_value(set_value(case, "contact.rolling_friction", 0.1), "contact.rolling", "epsd"))


def test_bed_that_does_not_fit_the_domain_is_refused(tmp_path):
    case = small_case(tmp_path, domain={"height": 0.01})
    with pytest.raises(InitialStateError, match="domain.height"):
        initial_grains(case)


@pytest.mark.parametrize("contact, hinted", [
    ({"rolling_friction": 0.2}, True),  # the constant torque, the default rolling model
    ({"rolling_friction": 0.2, "rolling": "epsd"}, False),
    ({}, False),
])
def test_a_bed_that_does_not_settle_says_when_its_rolling_resistance_lets_grains_creep(tmp_path, contact, hinted):
    """A rolling resistance without a spring cannot hold a loaded grain (docs/model.md: it rolls
    on at ω = R F Δt/I), so a bed made with it may never reach the kinetic-energy tolerance: the
    error says so and names the model that holds, and says nothing of it for the others."""
    case = small_case(tmp_path, bed={"max_settling_time": 0.002, "check_interval": 0.001}, contact=contact)
    with pytest.raises(WavebedError, match="did not settle within bed.max_settling_time") as error:
        make_bed(case)
    assert ("keeps no spring" in str(error.value)) == hinted
    assert ("use contact.rolling = 'epsd'" in str(error.value)) == hinted


def test_the_random_floor_placed_through_cells_is_the_one_placed_against_every_grain():
    """random_roughness compares a candidate with the grains of its neighbouring cells only; the
    reference below (the plain random sequential adsorption, against all accepted grains) must
    give the same floor to the bit, in 2D and 3D, on boxes of 2 to 25 cells across."""
    import numpy as np

    from wavebed.bed import random_roughness

    def reference(length, diameter, width, rng):
        area_cells = int(length / diameter) * (int(width / diameter) if width else 1)
        candidates = rng.uniform(0.0, 1.0, (200 * area_cells + 1000, 2)) * [length, width or 0.0]
        accepted, misses = [], 0
        for point in candidates:
            if accepted:
                gap = np.asarray(accepted) - point
                gap[:, 0] -= length * np.round(gap[:, 0] / length)
                if width:
                    gap[:, 1] -= width * np.round(gap[:, 1] / width)
                if np.min(np.hypot(gap[:, 0], gap[:, 1])) < diameter:
                    misses += 1
                    if misses >= 20 * area_cells:
                        break
                    continue
            accepted.append(point)
            misses = 0
        xy = np.asarray(accepted)
        return np.stack([xy[:, 0], xy[:, 1], -0.5 * diameter * rng.uniform(0.0, 1.0, len(xy))], axis=1)

    for args in ((0.04, 0.002, None), (0.02, 0.002, 0.01), (0.05, 0.003, 0.02), (0.0045, 0.002, 0.0045)):
        for seed in (1, 2):
            assert np.array_equal(random_roughness(*args, np.random.default_rng(seed)), reference(*args, np.random.default_rng(seed))), (args, seed)
