"""Grain motion in the x–z plane and in space, and the recorded step loop.

The plane kernels must give the space kernels' numbers to the last bit for a planar state (they
skip only products with exact zeros), the recorded step graph must give the kernel-by-kernel
launches' numbers to the last bit, and both motions must pass the analytic checks.
"""

import math

import numpy as np
import pytest
import warp as wp

from conftest import DIAMETER, MASS, PAPER_LAW
from wavebed.bed import initial_grains
from wavebed.build import box
from wavebed.config import case_from_dict
from wavebed.dem.bodies import Box, ParticleSet, Wall
from wavebed.dem.model import MAX_WALLS, GranularModel
from wavebed.physics.contact import ContactLaw
from wavebed.dem.motion import motions
from wavebed.errors import InitialStateError
from wavebed.physics.collisions import contact_duration, effective_mass, restitution_coefficient
from wavebed.registry import UnknownNameError

STATE = ("x", "v", "omega", "force", "torque", "history", "wall_history", "image")


def loose_bed(periodic=True, rolling=None, **kwargs):
    """60 grains placed loosely over hemispheres, falling under gravity with a fluid-like drag,
    a sideways push, and side walls when x is not periodic; ``rolling``: a rolling-resistance
    model at μ_r = 0.1."""

    case = case_from_dict({"domain": {"length": 0.04, "height": 0.03, "periodic_x": periodic}, "grains": {"count": 60}})
    particles = initial_grains(case)
    law = case.contact_law() if rolling is None else case.contact_law().replace(rolling_friction=0.1, rolling=rolling)
    model = GranularModel(
        particles, law, box(case.domain), gravity=(0.0, 0.0, -9.81),
        skin=case.time.neighbor_skin * DIAMETER, **kwargs,
    )
    mobile = model.mobile
    model.drag_coefficient.assign(np.where(mobile, 0.02 * MASS / 0.05, 0.0))
    model.fluid_velocity.assign(np.tile([0.05, 0.0, 0.0], (model.count, 1)))
    model.set_external_force(np.where(mobile[:, None], [0.3 * MASS, 0.0, 0.0], 0.0))
    return model, case.time.dt


def assert_same_state(a, b, names=STATE):
    """The states a checkpoint holds agree to the bit (each grain's own springs: the force kernel
    keeps a pair's spring in one of its two slots, the other one's is made from it)."""
    one, other = a.state_dict(), b.state_dict()
    for name in names:
        assert np.array_equal(one[name], other[name]), name


@pytest.mark.parametrize("periodic", [True, False], ids=["periodic", "side walls"])
def test_the_plane_kernels_give_the_space_kernels_numbers_to_the_bit(periodic):
    plane, dt = loose_bed(periodic, motion="plane")
    space, _ = loose_bed(periodic, motion="space")
    for model in (plane, space):
        model.step(dt, 4000)
    assert plane.rebuilds > 3 and plane.overlaps().max() > 0.0  # grains fell, touched, moved
    assert_same_state(plane, space)
    assert np.all(plane.x.numpy()[:, 1] == 0.0) and np.all(plane.omega.numpy()[:, [0, 2]] == 0.0)


def test_the_recorded_step_loop_gives_the_launched_steps_numbers_to_the_bit():
    # a list that starts too small grows during the run (recording the loop again mid-call); one
    # that never has to grow lists the same pairs in the same order, so all three agree
    recorded, dt = loose_bed(capture=True, neighbor_capacity=2)
    launched, _ = loose_bed(capture=False, neighbor_capacity=2)
    roomy, _ = loose_bed(capture=True, neighbor_capacity=64)
    for model in (recorded, launched, roomy):
        for chunk in (1, 2, 7, 500, 1, 2490):
            model.step(dt, chunk)
    assert recorded.capture and recorded._graph is not None and not launched.capture
    assert recorded.rebuilds == launched.rebuilds == roomy.rebuilds > 3
    assert recorded.capacity > 2 and roomy.capacity == 64
    assert_same_state(recorded, launched)
    for name in ("x", "v", "omega", "force", "torque", "wall_history"):
        assert np.array_equal(getattr(recorded, name).numpy(), getattr(roomy, name).numpy()), name


@wp.kernel
def log_clock(clock: wp.array(dtype=wp.float64), steps: wp.array(dtype=wp.int64), count: wp.array(dtype=wp.int32),
              times: wp.array(dtype=wp.float64), numbers: wp.array(dtype=wp.int64)):
    n = count[0]
    times[n] = clock[0]
    numbers[n] = steps[0]
    count[0] = n + 1


def test_a_coupled_step_runs_every_n_steps_at_its_time_in_the_loop_and_across_rebuilds():
    """``GranularModel.couple``: a stand-in fluid step (one recorded launch that logs the clock)
    runs after every step whose number n is a multiple of 3 (102, 105, … from the step number
    100 the caller set), with the clock at n Δt as the host computes it; the same in the recorded loop (through list rebuilds and a list
    that grows mid-call, where the host finishes the step) as launched kernel by kernel."""
    logs = []
    for capture in (True, False):
        model, dt = loose_bed(capture=capture, neighbor_capacity=2)
        clock = wp.zeros(1, dtype=wp.float64)
        count = wp.zeros(1, dtype=wp.int32)
        times = wp.zeros(2000, dtype=wp.float64)
        numbers = wp.zeros(2000, dtype=wp.int64)
        fluid = wp.launch(log_clock, dim=1, inputs=[clock, model.coupled_steps, count], outputs=[times, numbers], record_cmd=True)
        model.couple(fluid.launch, 3, clock)
        model.coupled_steps.assign(np.array([100], dtype=np.int64))  # a restart at step 100
        for chunk in (1, 2, 7, 500, 1, 2490):
            model.step(dt, chunk)
        assert model.rebuilds > 3 and model.capacity > 2
        assert int(model.coupled_steps.numpy()[0]) == 3101
        n = int(count.numpy()[0])
        logs.append((times.numpy()[:n], numbers.numpy()[:n]))
    expected = np.arange(102, 3101, 3)
    for times, numbers in logs:
        assert np.array_equal(numbers, expected)
        assert np.array_equal(times, np.array([int(k) * dt for k in expected]))


def test_loading_a_state_into_a_model_that_has_run_continues_from_that_state():
    # the recorded step must follow the lists a state load replaces, not keep the old ones
    used, dt = loose_bed()
    used.step(dt, 1500)
    saved = used.state_dict()
    used.step(dt, 1000)
    used.load_state_dict(saved)
    fresh, _ = loose_bed()
    fresh.load_state_dict(saved)
    for model in (used, fresh):
        model.step(dt, 1500)
    assert_same_state(used, fresh)


def test_rolling_springs_survive_list_rebuilds_growth_and_restarts_to_the_bit():
    # the elastic–plastic rolling model keeps a spring per contact: the recorded loop, a list that
    # grows, a state load and the plane kernels must all carry it as they carry the tangential one
    recorded, dt = loose_bed(rolling="epsd", capture=True, neighbor_capacity=2)
    launched, _ = loose_bed(rolling="epsd", capture=False, neighbor_capacity=2)
    space, _ = loose_bed(rolling="epsd", motion="space", neighbor_capacity=2)
    for model in (recorded, launched, space):
        model.step(dt, 2000)
    saved = recorded.state_dict()
    restarted, _ = loose_bed(rolling="epsd")
    restarted.load_state_dict(saved)
    for model in (recorded, launched, space, restarted):
        model.step(dt, 2000)
    assert recorded.rebuilds > 3 and recorded.capacity > 2
    assert np.abs(recorded.rolling_history.numpy()).max() > 0.0  # springs were loaded
    for other in (launched, space, restarted):
        assert_same_state(recorded, other, STATE + ("rolling_history", "wall_rolling_history"))
    with pytest.raises(InitialStateError, match="rolling_history"):
        loose_bed(rolling="epsd")[0].load_state_dict({k: v for k, v in saved.items() if k != "rolling_history"})


@pytest.mark.parametrize("motion", motions.names())
def test_every_motion_restitutes_a_head_on_collision_as_the_analytic_oscillator(motion):
    # e = exp(−πζ/√(1−ζ²)), t_c = π/√(k/m_eff − (η/2m_eff)²) (Schäfer, Dippel & Wolf 1996); 1 %
    k, eta, speed = 100.0, 5e-3, 0.1
    direction = np.array([1.0, 0.0, 0.0]) if motion == "plane" else np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0)
    centre = np.array([0.05, 0.0 if motion == "plane" else 0.05, 0.05])
    particles = ParticleSet(
        position=[centre, centre + 1.0001 * DIAMETER * direction],
        diameter=[DIAMETER] * 2, density=2650.0, fixed=[False, False],
        velocity=[speed * direction, -speed * direction],
    )
    law = ContactLaw(k, 0.25 * k, eta, 0.5 * eta, 0.577)
    model = GranularModel(particles, law, Box(0.2), gravity=(0.0, 0.0, 0.0), skin=0.2 * DIAMETER, motion=motion)
    m_eff = effective_mass(MASS, MASS)
    t_c = contact_duration(k, eta, m_eff)
    dt = t_c / 400.0
    model.compute_forces(dt)
    touching = []
    while len(touching) < 2 or touching[-1] or not any(touching):
        model.step(dt)
        touching.append(model.overlaps().max() > 0.0)
    v = model.velocities()
    e = np.dot(v[1] - v[0], direction) / (2.0 * speed)
    assert e == pytest.approx(restitution_coefficient(k, eta, m_eff), rel=0.01)
    assert sum(touching) * dt == pytest.approx(t_c, rel=0.01)
    assert np.allclose(np.cross(v[0], direction), 0.0, atol=1e-15)  # head-on stays head-on


@pytest.mark.parametrize(
    "motion, direction",
    [("plane", (1.0, 0.0, 0.0)), ("space", (1.0, 0.0, 0.0)), ("space", (0.0, 1.0, 0.0)), ("space", (0.6, 0.8, 0.0))],
    ids=["plane x", "space x", "space y", "space oblique"],
)
def test_a_sliding_sphere_ends_rolling_at_five_sevenths_of_its_speed(motion, direction):
    # A sphere thrown sliding without spin on a flat wall slows by friction until it rolls: its
    # angular momentum about the contact point, m v R + I ω, is conserved by any force acting at
    # that point, so it rolls at v = m v0 R / (m R + I/R) = (5/7) v0 for I = (2/5) m R²
    # (Routh, Dynamics of a System of Rigid Bodies, 1905, §222; the billiard-ball problem).
    g, v0 = 9.81, 0.05
    direction = np.asarray(direction)
    overlap = MASS * g / PAPER_LAW.normal_stiffness
    particles = ParticleSet(
        position=[[0.05, 0.0, 0.5 * DIAMETER - overlap]], diameter=[DIAMETER], density=2650.0,
        fixed=[False], velocity=[v0 * direction],
    )
    model = GranularModel(
        particles, PAPER_LAW, Box(0.2, True, [Wall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]),
        gravity=(0.0, 0.0, -g), skin=0.2 * DIAMETER, motion=motion,
    )
    t_roll = 2.0 * v0 / (7.0 * PAPER_LAW.friction * g)  # 1.3 ms; run well past it
    dt = 1e-5
    model.step(dt, int(round(8 * t_roll / dt)))
    v, w = model.velocities()[0], model.angular_velocities()[0]
    assert np.dot(v, direction) == pytest.approx(5.0 / 7.0 * v0, rel=0.01)
    # rolling: the contact point is at rest, v + ω × (−R e_z) = 0
    slip = v + np.cross(w, [0.0, 0.0, -0.5 * DIAMETER])
    assert np.linalg.norm(slip[:2]) < 0.01 * v0


@pytest.mark.parametrize(
    "change, what",
    [
        ({"position": [[0.05, 1e-4, 0.01]]}, "y = 0"),
        ({"velocity": [[0.0, 0.1, 0.0]]}, "y = 0"),
        ({"angular_velocity": [[1.0, 0.0, 0.0]]}, "spin about y"),
        ({"gravity": (0.0, -1.0, -9.81)}, "gravity"),
        ({"wall": Wall((0.0, 0.0, 0.0), (0.0, 1.0, 1.0))}, "wall normals"),
    ],
)
def test_the_plane_motion_refuses_what_would_leave_the_plane(change, what):
    state = {"position": [[0.05, 0.0, 0.01]], "velocity": None, "angular_velocity": None}
    state.update({k: v for k, v in change.items() if k in state})
    particles = ParticleSet(diameter=[DIAMETER], density=2650.0, fixed=[False], **state)
    walls = [change["wall"]] if "wall" in change else []
    gravity = change.get("gravity", (0.0, 0.0, -9.81))
    with pytest.raises(InitialStateError, match=what):
        GranularModel(particles, PAPER_LAW, Box(0.2, True, walls), gravity=gravity, skin=0.2 * DIAMETER)
    space = GranularModel(particles, PAPER_LAW, Box(0.2, True, walls), gravity=gravity, skin=0.2 * DIAMETER, motion="space")
    assert space.motion_name == "space"


def test_the_plane_motion_refuses_a_force_along_y_instead_of_dropping_it():
    particles = ParticleSet(position=[[0.05, 0.0, 0.01]], diameter=[DIAMETER], density=2650.0, fixed=[False])
    model = GranularModel(particles, PAPER_LAW, Box(0.2), skin=0.2 * DIAMETER)
    with pytest.raises(ValueError, match="along y"):
        model.set_external_force([[0.0, 1e-6, 0.0]])
    model.set_external_force([[1e-6, 0.0, 0.0]])


def test_an_unknown_motion_lists_the_known_ones():
    particles = ParticleSet(position=[[0.05, 0.0, 0.01]], diameter=[DIAMETER], density=2650.0, fixed=[False])
    with pytest.raises(UnknownNameError, match="plane, space"):
        GranularModel(particles, PAPER_LAW, Box(0.2), skin=0.2 * DIAMETER, motion="line")


def test_more_walls_than_the_flags_hold_is_an_error():
    particles = ParticleSet(position=[[0.05, 0.0, 0.01]], diameter=[DIAMETER], density=2650.0, fixed=[False])
    walls = [Wall((0.0, 0.0, -1.0 - i), (0.0, 0.0, 1.0)) for i in range(MAX_WALLS + 1)]
    with pytest.raises(InitialStateError, match=f"at most {MAX_WALLS}"):
        GranularModel(particles, PAPER_LAW, Box(0.2, True, walls), skin=0.2 * DIAMETER)


@pytest.mark.parametrize("fluid_every", [1, 3])
def test_the_recorded_fluid_step_gives_the_launched_fluid_steps_numbers_to_the_bit(fluid_every):
    from wavebed.fluid.coupled import CoupledModel
    from wavebed.fluid.in_bed import FluidModel, FluidSettings, LinearWave

    states = []
    for capture in (True, False):
        case = case_from_dict({"domain": {"length": 0.04, "height": 0.03}, "grains": {"count": 60}})
        particles = initial_grains(case)
        grains = GranularModel(
            particles, case.contact_law(), box(case.domain), gravity=(0.0, 0.0, -6.1), skin=0.2 * DIAMETER, capture=capture
        )
        settings = FluidSettings(length_x=0.04, computed_height=0.008, cell_size=4e-3, top="waves")
        model = CoupledModel(grains, FluidModel(settings, LinearWave(0.02, 2.0, 0.05, 0.008)), fluid_every=fluid_every)
        model.compute_forces(1e-5)
        for chunk in (1, 5, 300, 1694):
            model.step(1e-5, chunk)
        states.append((grains, model.fluid))
    (a, fa), (b, fb) = states
    assert a.rebuilds > 1 and np.abs(fa.u.numpy()).max() > 0.0
    assert_same_state(a, b)
    for name in ("u", "w", "p", "eps"):
        assert np.array_equal(getattr(fa, name).numpy(), getattr(fb, name).numpy()), name
