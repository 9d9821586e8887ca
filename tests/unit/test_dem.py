"""Grain dynamics: conservation laws, periodicity, neighbour list, and refusal of bad states."""

import math

import numpy as np
import pytest

from conftest import DIAMETER, MASS, PAPER_LAW, two_grains
from wavebed.dem.bodies import Box, ParticleSet, Wall, close_pairs
from wavebed.dem.model import GranularModel
from wavebed.physics.contact import ContactLaw
from wavebed.errors import InitialStateError, InstabilityError, TimeStepError

ELASTIC = ContactLaw(100.0, 25.0, 0.0, 0.0, 0.0, tangential="frictionless")


def gas(rng, count=80, length=0.03, height=0.03, speed=0.2):
    """Grains on a jittered lattice with random velocities (no overlaps)."""
    columns = int(length / (1.5 * DIAMETER))
    sites = rng.choice(columns * columns, size=count, replace=False)
    x = (sites % columns + 0.5) * length / columns
    z = (sites // columns + 0.5) * 1.5 * DIAMETER + DIAMETER
    position = np.stack([x, np.zeros(count), z], axis=1)
    velocity = rng.normal(0.0, speed, (count, 3))
    velocity[:, 1] = 0.0
    spin = np.zeros((count, 3))
    spin[:, 1] = rng.normal(0.0, 50.0, count)
    return ParticleSet(position=position, diameter=np.full(count, DIAMETER), density=2650.0, fixed=np.zeros(count, bool), velocity=velocity, angular_velocity=spin)


def total_energy(model, gravity):
    """Kinetic + gravitational + elastic energy [J] for the frictionless linear spring law."""
    x = model.positions()
    r = 0.5 * model.diameter
    elastic = 0.0
    pairs = close_pairs(x, r, model.box, 0.0)
    if len(pairs):
        dx = x[pairs[:, 1]] - x[pairs[:, 0]]
        dx[:, 0] -= model.box.length_x * np.round(dx[:, 0] / model.box.length_x)
        delta = r[pairs[:, 0]] + r[pairs[:, 1]] - np.linalg.norm(dx, axis=1)
        elastic += 0.5 * model.contact.normal_stiffness * np.sum(np.clip(delta, 0, None) ** 2)
    for wall in model.box.walls:
        depth = r - (x - np.asarray(wall.point)) @ np.asarray(wall.normal)
        elastic += 0.5 * model.contact.normal_stiffness * np.sum(np.clip(depth, 0, None) ** 2)
    potential = -np.sum(model.mass * (x @ np.asarray(gravity)))
    return model.kinetic_energy() + potential + elastic


def test_undamped_frictionless_system_conserves_energy(rng):
    # Velocity Verlet is symplectic: for this conservative system the energy error stays bounded,
    # O((ω dt)²), with no drift. Bound: 0.5 % of the kinetic energy over 40 contact times at
    # 60 steps per contact (measured 0.1 %).
    gravity = (0.0, 0.0, -9.81)
    particles = gas(rng)
    model = GranularModel(particles, ELASTIC, Box(0.03, True, [Wall((0, 0, 0), (0, 0, 1))]), gravity=gravity, skin=0.2 * DIAMETER)
    t_c = math.pi * math.sqrt(MASS / 2 / 100.0)
    dt = t_c / 60
    model.compute_forces(dt)
    e0 = total_energy(model, gravity)
    k0 = model.kinetic_energy()
    energies = []
    for _ in range(40):
        model.step(dt, 60)
        energies.append(total_energy(model, gravity))
    error = np.abs(np.array(energies) - e0).max() / k0
    assert error < 5e-3
    # no drift: the last quarter is no worse than the first
    assert np.abs(np.array(energies[-10:]) - e0).max() < 3 * np.abs(np.array(energies[:10]) - e0).max() + 1e-3 * k0


def test_momentum_is_conserved_in_periodic_x(rng):
    particles = gas(rng, count=100)
    model = GranularModel(particles, PAPER_LAW, Box(0.03, True, []), gravity=(0, 0, 0), skin=0.2 * DIAMETER)
    p0 = (particles.mass[:, None] * particles.velocity).sum(axis=0)
    dt = 1e-5
    model.compute_forces(dt)
    model.step(dt, 3000)
    p = (model.mass[:, None] * model.velocities()).sum(axis=0)
    scale = np.sum(particles.mass * np.linalg.norm(particles.velocity, axis=1))
    assert np.abs(p - p0).max() < 1e-13 * scale
    assert model.kinetic_energy() < 0.9 * 0.5 * np.sum(particles.mass * np.sum(particles.velocity**2, axis=1))
    assert model.rebuilds > 1


def test_a_grain_crossing_x_equals_l_reenters_at_zero_with_its_velocity():
    length = 0.02
    particles = ParticleSet(position=[[length - 1e-4, 0, 0.01]], diameter=[DIAMETER], density=2650.0, fixed=[False], velocity=[[0.3, 0, 0.05]])
    model = GranularModel(particles, PAPER_LAW, Box(length, True, []), gravity=(0, 0, 0), skin=0.2 * DIAMETER)
    model.compute_forces(1e-5)
    model.step(1e-5, 100)
    x, v = model.positions()[0], model.velocities()[0]
    assert x[0] == pytest.approx(0.3 * 100e-5 - 1e-4, rel=1e-9)
    assert np.array_equal(v, [0.3, 0.0, 0.05])
    assert model.images()[0] == 1  # one crossing of x = L: unwrapped x = x + L


def test_collision_across_the_periodic_boundary_matches_one_inside():
    length, half_gap = 0.08, 0.5 * DIAMETER * 1.000155  # contact starts mid-step, not on a razor edge

    def pair(xa, xb):
        particles = ParticleSet(
            position=[[xa, 0, 0.01], [xb, 0, 0.01]], diameter=[DIAMETER, DIAMETER], density=2650.0,
            fixed=[False, False], velocity=[[0.1, 0, 0], [-0.1, 0, 0]],
        )
        return GranularModel(particles, PAPER_LAW, Box(length, True, []), gravity=(0, 0, 0), skin=0.2 * DIAMETER)

    inside = pair(0.5 * length - half_gap, 0.5 * length + half_gap)
    across = pair(length - half_gap, half_gap)
    for model in (inside, across):
        model.compute_forces(1e-6)
        model.step(1e-6, 1500)
    assert np.allclose(across.velocities(), inside.velocities(), rtol=0, atol=1e-9)
    assert across.velocities()[1, 0] > 0.07  # they did bounce


@pytest.mark.parametrize("ordered", [True, False], ids=["ordered", "unordered"])
def test_neighbor_list_grows_on_overflow_and_matches_brute_force(rng, ordered):
    """Every pair within the skin: from both sides for the ordered sums (the full list), once, in
    the lower index's row, for the unordered kernel (the half list); each grain's partners in
    ascending global id (the order its contact forces are summed in)."""
    particles = gas(rng, count=150, length=0.04, speed=0.0)
    small = GranularModel(particles, PAPER_LAW, Box(0.04, True, []), gravity=(0, 0, 0), skin=1.0 * DIAMETER, neighbor_capacity=1,
                          ordered_sums=ordered)
    assert small.capacity > 1
    count = small.neighbor_count.numpy()
    rows = small.neighbors.numpy().reshape(small.count, small.capacity)
    listed = {(i, int(j)) for i in range(small.count) for j in rows[i, : count[i]]}
    pairs = {(int(min(p)), int(max(p))) for p in close_pairs(particles.position, 0.5 * particles.diameter, small.box, 1.0 * DIAMETER)}
    assert listed == (pairs | {(j, i) for i, j in pairs} if ordered else pairs)
    assert all(np.all(np.diff(rows[i, : count[i]]) > 0) for i in range(small.count))


@pytest.mark.parametrize("ordered", [True, False], ids=["ordered", "unordered"])
def test_every_slot_holding_a_spring_is_flagged_and_an_ended_contact_holds_none(rng, ordered):
    """The force kernel reads a listed partner's spring only where its slot is flagged
    (kernels.may_hold_spring). Skipping the rest is exact only if every slot that holds a spring
    is flagged, and a contact that ends is cleared: both checked through collisions against a
    floor, and on a model restarted from this one's state."""
    particles = gas(rng, count=150, length=0.04, speed=0.3)
    box = Box(0.04, True, [Wall((0, 0, 0), (0, 0, 1))])

    def model_of():
        return GranularModel(particles, PAPER_LAW, box, gravity=(0, 0, -9.81), skin=0.5 * DIAMETER, ordered_sums=ordered)

    def slots(model):
        count = model.neighbor_count.numpy()
        partner = model.neighbors.numpy().reshape(model.count, model.capacity)
        listed = np.arange(model.capacity)[None, :] < count[:, None]
        held = listed & np.any(model.history.numpy().reshape(model.count, model.capacity, 3) != 0.0, axis=2)
        flagged = ((model.spring_flags.numpy()[:, None] >> np.arange(model.capacity)[None, :]) & 1) == 1
        return partner, listed, held, flagged

    model = model_of()
    dt = 1e-5
    model.compute_forces(dt)
    springs_seen = ended_seen = 0
    held_before: set[tuple[int, int]] = set()
    for _ in range(20):
        model.step(dt, 50)
        partner, listed, held, flagged = slots(model)
        assert not np.any(held & ~flagged)
        x = model.positions()
        gap = x[partner] - x[:, None, :]
        gap[..., 0] -= 0.04 * np.round(gap[..., 0] / 0.04)
        apart = listed & (np.linalg.norm(gap, axis=2) > DIAMETER)
        evaluating = np.ones_like(listed) if ordered else partner > np.arange(model.count)[:, None]
        assert not np.any(held & apart & evaluating)
        springs_seen += int(held.sum())
        ended = apart & evaluating
        ended_seen += len(held_before & set(zip(np.nonzero(ended)[0].tolist(), partner[ended].tolist())))
        held_before = set(zip(np.nonzero(held)[0].tolist(), partner[held].tolist()))
    assert springs_seen > 0 and ended_seen > 0
    restarted = model_of()
    restarted.load_state_dict(model.state_dict())
    partner, listed, held, flagged = slots(restarted)
    assert np.array_equal(held, flagged)  # recomputed exactly from the springs read back
    for each in (model, restarted):
        each.step(dt, 200)
    assert np.array_equal(model.positions(), restarted.positions())


def test_a_half_list_is_saved_as_the_full_list_and_read_back_as_it_was(rng):
    """A checkpoint keeps the full list whatever the model holds (state.full_rows), so that any
    model continues from it. The unordered model's half list, saved, is the list an ordered model
    builds at the same positions, each pair's other spring the negative; read back into an
    unordered model it is its rows again, slot for slot (state.half_rows), and the two continue
    to the bit (an ordered model continuing from it: tests/parallel/test_grains_decomposed.py)."""
    particles = gas(rng, count=150, length=0.04, speed=0.3)
    box = Box(0.04, True, [Wall((0, 0, 0), (0, 0, 1))])

    def model_of(ordered):
        return GranularModel(particles, PAPER_LAW, box, gravity=(0, 0, -9.81), skin=0.5 * DIAMETER, ordered_sums=ordered)

    dt = 1e-5
    half = model_of(False)
    half.compute_forces(dt)
    half.step(dt, 600)
    saved = half.state_dict()
    # an ordered model's list built where the half list was (x_reference)
    at_build = ParticleSet(position=saved["x_reference"], diameter=particles.diameter, density=particles.density, fixed=particles.fixed)
    full = GranularModel(at_build, PAPER_LAW, box, gravity=(0, 0, -9.81), skin=0.5 * DIAMETER, ordered_sums=True, check=False)
    full.build_neighbor_list()

    def partners(rows, count):
        return [tuple(rows[a, : count[a]]) for a in range(len(count))]

    rows = saved["neighbors"].reshape(half.count, -1)
    assert partners(rows, saved["neighbor_count"]) == partners(full.neighbors.numpy().reshape(full.count, -1), full.neighbor_count.numpy())
    springs = saved["history"].reshape(half.count, -1, 3)
    i, k = np.nonzero(np.any(springs != 0.0, axis=2))
    j = rows[i, k]
    back = np.array([np.flatnonzero(rows[a] == b)[0] for a, b in zip(j, i)])
    assert len(i) > 0 and np.array_equal(springs[j, back], -springs[i, k])
    again = model_of(False)
    again.load_state_dict(saved)
    for name in ("neighbor_count", "neighbors", "history", "spring_flags"):
        ours, theirs = getattr(half, name).numpy(), getattr(again, name).numpy()
        if name != "neighbor_count" and half.capacity != again.capacity:
            shape = (half.count, -1) + ours.shape[1:]
            ours, theirs = ours.reshape(shape), theirs.reshape(shape)
            narrow = min(ours.shape[1], theirs.shape[1])
            assert not np.any(ours[:, narrow:]) and not np.any(theirs[:, narrow:])
            ours, theirs = ours[:, :narrow], theirs[:, :narrow]
        assert np.array_equal(ours, theirs), name
    for each in (half, again):
        each.step(dt, 300)
    assert np.array_equal(half.positions(), again.positions())


def test_spin_damping_decays_the_spin_exponentially_and_stops_when_switched_off():
    """A lone grain spinning in space under the settling spin drag −c I ω: dω/dt = −c ω, so
    ω(t) = ω0 e^(−ct), to within c Δt relative (a drag is evaluated with the half-step spin,
    which makes it first order: the model's docstring); once c is set to zero (the force kernel
    then no longer reads the drag), the spin stays."""
    spin = np.array([[3.0, -2.0, 5.0]])
    particles = ParticleSet(position=[[0.01, 0.01, 0.01]], diameter=[DIAMETER], density=2650.0, fixed=[False], angular_velocity=spin)
    model = GranularModel(particles, PAPER_LAW, Box(0.0, False, []), gravity=(0, 0, 0), spin_damping=50.0, skin=0.2 * DIAMETER,
                          motion="space")
    dt = 1e-5
    model.compute_forces(dt)
    model.step(dt, 2000)
    assert model.angular_velocities()[0] == pytest.approx(spin[0] * math.exp(-50.0 * 2000 * dt), rel=50.0 * dt)
    model.set_body_force((0, 0, 0), 0.0, 0.0)
    model.step(dt, 1)  # the kick of the torque evaluated before the switch
    held = model.angular_velocities()[0]
    model.step(dt, 500)
    assert model.angular_velocities()[0] == pytest.approx(held, rel=1e-12)
    model.set_body_force((0, 0, 0), 0.0, 50.0)
    model.step(dt, 500)
    assert model.angular_velocities()[0] == pytest.approx(held * math.exp(-50.0 * 500 * dt), rel=50.0 * dt)


def test_overlapping_initial_grains_are_refused_by_name():
    with pytest.raises(InitialStateError, match=r"initial grains 0 at .* and 1 at .* overlap by 5\.000e-04 m \(25\.00% of d\)"):
        two_grains(0.75 * DIAMETER, [0, 0, 0], [0, 0, 0])


def test_grain_through_a_wall_is_refused():
    with pytest.raises(InitialStateError, match="penetrates the wall"):
        two_grains(3 * DIAMETER, [0, 0, 0], [0, 0, 0], walls=[Wall((0, 0, 0.0105), (0, 0, 1.0))])


def test_time_step_that_does_not_resolve_the_contact_is_refused():
    model = two_grains(2 * DIAMETER, [0, 0, 0], [0, 0, 0])
    model.check_time_step(1e-5)  # the paper's dt: 74 steps per contact
    with pytest.raises(TimeStepError, match=r"resolves the shortest contact .* in 7\.4 steps; at least 20"):
        model.check_time_step(1e-4)


def test_nan_stops_with_the_grain_named():
    model = two_grains(2 * DIAMETER, [0, 0, 0], [0, 0, 0])
    bad = model.velocities()
    bad[1, 2] = np.nan
    model.v.assign(bad)
    with pytest.raises(InstabilityError, match="grain 1 has a non-finite state") as error:
        model.check_health(1e-5, 0.5, 50000, 0.25)
    assert error.value.quantity == "NaN" and error.value.index == 1


def test_runaway_overlap_stops_with_the_grain_named():
    soft = ContactLaw(1.0, 0.25, 0.0, 0.0, 0.5)
    model = two_grains(DIAMETER * 1.0001, [2.0, 0, 0], [-2.0, 0, 0], law=soft)
    model.compute_forces(1e-5)
    model.step(1e-5, 30)
    with pytest.raises(InstabilityError, match="runaway overlap") as error:
        model.check_health(1e-5, 3e-4, 30, 0.25)
    assert error.value.quantity == "overlap"


def test_a_grain_leaving_the_top_of_the_domain_stops_the_run():
    particles = ParticleSet(position=[[0.01, 0, 0.009]], diameter=[DIAMETER], density=2650.0, fixed=[False], velocity=[[0, 0, 1.0]])
    model = GranularModel(particles, PAPER_LAW, Box(0.02, True, [], height=0.01), gravity=(0, 0, 0), skin=0.2 * DIAMETER)
    model.step(1e-5, 200)
    with pytest.raises(InstabilityError, match="grain 0 at z = 0.011 m has left the domain") as error:
        model.check_health(1e-5, 2e-3, 200, 0.25)
    assert error.value.quantity == "position"


def test_an_unknown_or_missing_device_is_a_clear_error():
    from wavebed.devices import resolve_device

    with pytest.raises(InitialStateError, match=r"device 'tpu' is not available here .* available: cpu"):
        resolve_device("tpu")


def test_the_neighbour_search_grid_spans_the_grains_height_within_its_cell_budget():
    """A tall, narrow bed (10 d × 5 d, 40 d deep, as the validation's sheet-flow tunnel) gets a cell
    a search radius high through its whole depth, not z folded onto the x count (which made each
    query walk ~4 grains' cells for one); a bed whose full grid would exceed the budget folds z."""
    from wavebed.dem.model import HASH_GRID_CELLS_PER_GRAIN, hash_grid_dims

    radius = 2.4e-3
    box = Box(length_x=0.02, length_y=0.01)
    tall = np.zeros((2000, 3))
    tall[:, 2] = np.linspace(0.0, 0.08, 2000)
    assert hash_grid_dims(box, tall, radius) == (9, 5, math.ceil(0.08 / radius) + 2)
    wide = Box(length_x=2.0, length_y=2.0)
    cells_x, cells_y, cells_z = hash_grid_dims(wide, tall, radius)
    assert (cells_x, cells_y) == (834, 834) and cells_z == 1
    assert cells_x * cells_y * 1 > HASH_GRID_CELLS_PER_GRAIN * len(tall)  # x and y are never folded to save cells
    assert hash_grid_dims(box, np.zeros((0, 3)), radius) == (9, 5, 2)
