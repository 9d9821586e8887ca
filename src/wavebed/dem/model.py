"""The grain model: state of every grain and ``step(dt)``; no clock, no output (see simulation).

Time integration is velocity Verlet (kick–drift–kick, as LAMMPS ``nve/sphere``):

    v(t+Δt/2) = v(t) + Δt F(t)/2m;   x(t+Δt) = x(t) + Δt v(t+Δt/2);
    F(t+Δt) = F(x(t+Δt), v(t+Δt/2));  v(t+Δt) = v(t+Δt/2) + Δt F(t+Δt)/2m,

and the same for the angular velocity with the torque and I = (2/5) m R². The model stores the
half-step velocities and merges the two half kicks of consecutive steps into one (leapfrog form),
so a step is two kernels (drift, forces); full-step velocities are formed on demand for output.
The trajectory is therefore independent of how steps are grouped into calls, which makes
restarts bit-for-bit. The steps between two neighbour-list rebuilds are replayed from a recorded
graph (see ``capture``), so Python is entered once per rebuild, not twice per step.

For conservative forces it is second order and symplectic (energy error bounded, no drift); a
linear contact of angular frequency ω = √(k/m_eff) is stable for ω Δt < 2, i.e. more than π steps
per contact time. Velocity-dependent (damping, friction) forces are evaluated with the half-step
velocity, which makes them first order; wavebed therefore asks for at least 20 steps per contact
(see ``check_time_step``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import warp as wp

from wavebed.dem import kernels
from wavebed.dem.motion import motions
from wavebed.errors import InitialStateError, InstabilityError, TimeStepError
from wavebed.physics.contact import (
    ContactLaw,
    effective_mass,
    make_contact_law,
    normal_models,
    rolling_models,
)

vec3 = wp.vec3d

CPU_GRAINS_PER_THREAD = 64

INITIAL_OVERLAP_TOLERANCE = 0.01
"""Largest overlap, as a fraction of the smaller diameter, accepted in a user's initial state. A
settled bed carries contact overlaps of order m g' × layers / k_n (0.2 % of d in the paper's bed,
more in deep beds); beds made by settling are checked against the run's `time.max_overlap`."""


@dataclass
class ParticleSet:
    """Grains on the host, SI units. Fixed grains (bed roughness) never move."""

    position: np.ndarray  # (N, 3) m
    diameter: np.ndarray  # (N,) m
    density: np.ndarray  # (N,) kg/m³
    fixed: np.ndarray  # (N,) bool
    velocity: np.ndarray | None = None  # (N, 3) m/s
    angular_velocity: np.ndarray | None = None  # (N, 3) rad/s

    def __post_init__(self) -> None:
        n = len(self.diameter)
        self.position = np.asarray(self.position, dtype=np.float64).reshape(n, 3)
        self.diameter = np.asarray(self.diameter, dtype=np.float64)
        self.density = np.broadcast_to(np.asarray(self.density, dtype=np.float64), (n,)).copy()
        self.fixed = np.asarray(self.fixed, dtype=bool).reshape(n)
        zeros = np.zeros((n, 3))
        self.velocity = zeros.copy() if self.velocity is None else np.asarray(self.velocity, np.float64).reshape(n, 3)
        if self.angular_velocity is None:
            self.angular_velocity = zeros.copy()
        self.angular_velocity = np.asarray(self.angular_velocity, np.float64).reshape(n, 3)

    @property
    def count(self) -> int:
        return len(self.diameter)

    @property
    def mass(self) -> np.ndarray:
        return self.density * math.pi * self.diameter**3 / 6.0


@dataclass(frozen=True)
class Wall:
    """An infinite plane; ``normal`` points into the domain."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]


@dataclass
class Box:
    """The box the grains live in: periodic in x, and in y for a 3D bed of width ``length_y``."""

    length_x: float
    periodic_x: bool = True
    walls: list[Wall] = field(default_factory=list)
    height: float = math.inf  # a grain above it has left the domain
    length_y: float = 0.0  # width of a 3D bed; 0: the quasi-2D slice at y = 0
    walls_y: bool = False  # a 3D bed between side walls (given in ``walls``), not periodic in y

    @property
    def periodic_y(self) -> bool:
        return self.length_y > 0.0 and not self.walls_y


def resolve_device(name: str):
    """The Warp device called ``name`` ("cpu", "cuda", "cuda:1"), or an error listing those there are."""
    try:
        return wp.get_device(name)
    except (RuntimeError, ValueError) as error:
        available = ", ".join(str(d) for d in wp.get_devices())
        raise InitialStateError(f"device {name!r} is not available here ({error}); available: {available}") from None


_FORCE_KERNELS: dict[tuple[str, str, str, str], object] = {}
_KICK_DRIFT_KERNELS: dict[str, object] = {}

MAX_STEPS_PER_REPLAY = 2**30
"""Steps one replay of the recorded loop may take (its counter is an int32 on the device)."""

MAX_WALLS = 31
"""Walls a grain may touch are flagged in the bits of one int32 per grain."""


def force_kernel(law: ContactLaw, motion: str = "plane"):
    """The compiled force kernel of a contact law and a motion (one per combination)."""
    key = (law.normal, law.damping, law.tangential, law.rolling, motion)
    if key not in _FORCE_KERNELS:
        _FORCE_KERNELS[key] = kernels.make_force_kernel(
            make_contact_law(*key[:3]), normal_models[law.normal].function, rolling_models[law.rolling], motions[motion]
        )
    return _FORCE_KERNELS[key]


def kick_drift_kernel(motion: str = "plane"):
    """The compiled leapfrog kernel of a motion."""
    if motion not in _KICK_DRIFT_KERNELS:
        _KICK_DRIFT_KERNELS[motion] = kernels.make_kick_drift_kernel(motions[motion])
    return _KICK_DRIFT_KERNELS[motion]


class GranularModel:
    """State of all grains on one device and the step that advances it.

    Parameters
    ----------
    particles : the grains (mobile and fixed).
    contact : law for grain–grain and grain–fixed-grain contacts.
    box : periodic length and walls.
    wall_contact : law for grain–wall contacts (default: ``contact``).
    gravity : body acceleration [m/s²] on mobile grains (a reduced value accounts for buoyancy
        when there is no fluid).
    background_damping : rate c [1/s] of an extra drag −c m v, used only to settle a bed.
    spin_damping : rate [1/s] of an extra drag −c I ω on the spin, used only to settle a 3D bed,
        where a grain spinning about the normal of its contacts meets no contact force.
    skin : Verlet skin [m]: the list holds pairs closer than R_i + R_j + skin and is rebuilt
        once any grain has moved skin/2.
    motion : ``"plane"`` (the default: centres in y = 0, spin about y, as in the paper) or
        ``"space"`` (free 3D motion); see :mod:`wavebed.dem.motion`. A state, gravity or wall
        that would leave the plane is refused for ``"plane"``.
    device : ``"cpu"`` or ``"cuda"``; physics code never branches on it.
    capture : replay the steps between neighbour-list rebuilds from a recorded graph (a CUDA
        graph on a GPU, which needs CUDA 12.4+, else it is off; Warp's native replay on the
        CPU): ~1 µs a step instead of ~10 µs of Python launches. ``False`` launches kernel by
        kernel, with the same results to the bit.

    The non-contact forces are read from ``external_force``, ``drag_coefficient`` and
    ``fluid_velocity`` (set by a fluid); after writing them call :meth:`update_body_forces`, or
    write the body forces in the same kernel through ``body_forces`` (``kernels.set_body_force``),
    as the fluids' exchanges do.
    """

    def __init__(
        self,
        particles: ParticleSet,
        contact: ContactLaw,
        box: Box,
        *,
        wall_contact: ContactLaw | None = None,
        gravity: tuple[float, float, float] = (0.0, 0.0, -9.81),
        background_damping: float = 0.0,
        spin_damping: float = 0.0,
        skin: float,
        motion: str = "plane",
        device: str = "cpu",
        capture: bool = True,
        neighbor_capacity: int = 8,
        initial_overlap_tolerance: float = INITIAL_OVERLAP_TOLERANCE,
    ):
        wall_contact = wall_contact or contact
        if (wall_contact.normal, wall_contact.damping, wall_contact.tangential, wall_contact.rolling) != (
            contact.normal,
            contact.damping,
            contact.tangential,
            contact.rolling,
        ):
            raise ValueError("grain–grain and grain–wall contacts must use the same sub-models")
        self.device = resolve_device(device)
        self.motion = motions[motion]
        self.motion_name = motion
        self.contact = contact
        self.wall_contact = wall_contact
        self.box = box
        self.skin = float(skin)
        self.count = particles.count
        self.mobile = ~particles.fixed
        self.diameter = particles.diameter.copy()
        self.mass = particles.mass
        self.search_radius = float(particles.diameter.max() + self.skin)
        for axis, periodic, length in (("x", box.periodic_x, box.length_x), ("y", box.periodic_y, box.length_y)):
            if periodic and length <= 2.0 * self.search_radius:
                raise InitialStateError(
                    f"periodic length {length} m in {axis} must exceed twice the neighbour cut-off "
                    f"({self.search_radius} m)"
                )
        if len(box.walls) > MAX_WALLS:
            raise InitialStateError(f"{len(box.walls)} walls given; at most {MAX_WALLS} are supported")
        self._check_initial_state(particles, initial_overlap_tolerance)
        self._check_motion(particles, gravity)

        inverse_mass = np.where(particles.fixed, 0.0, 1.0 / self.mass)
        inertia = 0.4 * self.mass * (0.5 * self.diameter) ** 2
        inverse_inertia = np.where(particles.fixed, 0.0, 1.0 / inertia)

        d = self.device
        # launch shape only: on the CPU one thread per grain would cost more set-up than physics
        self.per_thread = 1 if d.is_cuda else CPU_GRAINS_PER_THREAD
        self.threads = -(-self.count // self.per_thread)
        self.x = wp.array(particles.position, dtype=vec3, device=d)
        self.image = wp.zeros(self.count, dtype=wp.int32, device=d)  # periodic crossings of x = L
        # full-step velocities until the first force evaluation, half-step ones after it
        self.v = wp.array(particles.velocity * self.mobile[:, None], dtype=vec3, device=d)
        self.omega = wp.array(particles.angular_velocity * self.mobile[:, None], dtype=vec3, device=d)
        self._half_step_dt: float | None = None
        self._v_full = wp.zeros(self.count, dtype=vec3, device=d)
        self._omega_full = wp.zeros(self.count, dtype=vec3, device=d)
        self.force = wp.zeros(self.count, dtype=vec3, device=d)
        self.torque = wp.zeros(self.count, dtype=vec3, device=d)
        self.external_force = wp.zeros(self.count, dtype=vec3, device=d)
        # a fluid's drag on each grain, c_i (u_f,i − u_p,i), with c_i and u_f,i set by the fluid
        self.drag_coefficient = wp.zeros(self.count, dtype=wp.float64, device=d)
        self.fluid_velocity = wp.zeros(self.count, dtype=vec3, device=d)
        self.radius = wp.array(0.5 * self.diameter, dtype=wp.float64, device=d)
        self.mass_array = wp.array(self.mass, dtype=wp.float64, device=d)
        self.inverse_mass = wp.array(inverse_mass, dtype=wp.float64, device=d)
        # the grains' own inverse masses, for the contacts' m* (added mass changes only the motion)
        self.contact_inverse_mass = wp.array(inverse_mass, dtype=wp.float64, device=d)
        self.contact_inverse_inertia = wp.array(inverse_inertia, dtype=wp.float64, device=d)
        self.inverse_inertia = wp.array(inverse_inertia, dtype=wp.float64, device=d)
        self.fixed = wp.array(particles.fixed.astype(np.int32), dtype=wp.int32, device=d)
        self._overlap_ratio = wp.zeros(self.count, dtype=wp.float64, device=d)
        self.body_force = wp.zeros(self.count, dtype=vec3, device=d)
        self.linear_drag = wp.zeros(self.count, dtype=wp.float64, device=d)
        self.near_walls = wp.zeros(self.count, dtype=wp.int32, device=d)

        walls = box.walls
        self.wall_point = wp.array(np.array([w.point for w in walls]).reshape(-1, 3), dtype=vec3, device=d)
        self.wall_normal = wp.array(
            np.array([np.asarray(w.normal) / np.linalg.norm(w.normal) for w in walls]).reshape(-1, 3),
            dtype=vec3,
            device=d,
        )
        self.wall_history = wp.zeros(self.count * len(walls), dtype=vec3, device=d)
        # the rolling springs, where the rolling model keeps them; a placeholder otherwise
        self.rolling_springs = contact.rolling_spring
        self.wall_rolling_history = wp.zeros(self.count * len(walls) if self.rolling_springs else 1, dtype=vec3, device=d)

        self.domain = kernels.Domain()
        self.domain.length_x = float(box.length_x)
        self.domain.periodic_x = int(box.periodic_x)
        self.domain.length_y = float(box.length_y)
        self.domain.periodic_y = int(box.periodic_y)
        self._gravity = wp.zeros(1, dtype=vec3, device=d)
        self._background_damping = wp.zeros(1, dtype=wp.float64, device=d)

        self.capacity = int(neighbor_capacity)
        self._allocate_lists(self.capacity)
        self.x_reference = wp.zeros(self.count, dtype=vec3, device=d)
        # [0]: a grain has moved half the skin (set by the drift); [1]: steps left in this call
        self._counters = wp.zeros(2, dtype=wp.int32, device=d)
        # the host's view of them: the same memory on the CPU, a pinned staging copy on a GPU
        self._counters_host = self._counters.numpy() if d.is_cpu else None
        self._counters_staging = None if d.is_cpu else wp.zeros(2, dtype=wp.int32, device="cpu", pinned=True)
        self._list_valid = wp.zeros(1, dtype=wp.int32, device=d)
        self._go = wp.zeros(1, dtype=wp.int32, device=d)
        # a coupled fluid's step inside the step loop (``couple``): the steps counted and whether
        # the fluid is due after the last one (the host reads it where it finishes a step itself)
        self._coupling = None
        self.coupled_steps = wp.zeros(1, dtype=wp.int64, device=d)
        self._fluid_due = wp.zeros(1, dtype=wp.int32, device=d)
        self._fluid_due_host = self._fluid_due.numpy() if d.is_cpu else None
        self._one = wp.ones(1, dtype=wp.int32, device=d)
        # a GPU replays the loop with conditional graph nodes, which need CUDA 12.4+
        self.capture = bool(capture) and (d.is_cpu or wp.is_conditional_graph_supported())
        self._most_neighbors = wp.zeros(1, dtype=wp.int32, device=d)
        cells = max(1, min(1024, int(math.ceil(box.length_x / self.search_radius))))
        cells_y = max(1, min(1024, int(math.ceil(box.length_y / self.search_radius)))) if box.length_y > 0 else 1
        self._grid = wp.HashGrid(cells, cells_y, cells, device=d, dtype=wp.float64)
        self._force_kernel = force_kernel(contact, motion)
        self._kick_drift_kernel = kick_drift_kernel(motion)
        self._recorded_dt: float | None = None
        # what a fluid's exchange writes the body forces through (kernels.set_body_force)
        self.body_forces = kernels.BodyForces()
        self.body_forces.mass = self.mass_array
        self.body_forces.fixed = self.fixed
        self.body_forces.gravity = self._gravity
        self.body_forces.background_damping = self._background_damping
        self.body_forces.body_force = self.body_force
        self.body_forces.linear_drag = self.linear_drag
        self._body_force_launch = wp.launch(
            kernels.combine_body_forces,
            dim=self.threads,
            inputs=[self.body_forces, self.external_force, self.drag_coefficient, self.fluid_velocity, self.per_thread],
            device=d,
            record_cmd=True,
        )
        self.spin_drag = wp.zeros(self.count, dtype=wp.float64, device=d)
        self._inertia = np.where(self.mobile, inertia, 0.0)
        self.set_body_force(gravity, background_damping, spin_damping)
        self.rebuilds = 0
        self.build_neighbor_list()

    # --- set-up -------------------------------------------------------------------------------

    def _check_initial_state(self, particles: ParticleSet, overlap_tolerance: float) -> None:
        """Refuse grains that start overlapping (beyond round-off) or outside the box."""
        position, radius = particles.position, 0.5 * particles.diameter
        if not np.all(np.isfinite(position)):
            bad = int(np.flatnonzero(~np.isfinite(position).all(axis=1))[0])
            raise InitialStateError(f"grain {bad} has a non-finite position {position[bad]}")
        for axis, periodic, length in ((0, self.box.periodic_x, self.box.length_x), (1, self.box.periodic_y, self.box.length_y)):
            if periodic:
                outside = (position[:, axis] < 0) | (position[:, axis] >= length)
                if outside.any():
                    bad = int(np.flatnonzero(outside)[0])
                    raise InitialStateError(
                        f"grain {bad} at {'xy'[axis]} = {position[bad, axis]} m lies outside the periodic box [0, {length})"
                    )
        pairs = _close_pairs(position, radius, self.box, 0.0)
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            gap = _pair_distance(position, i, j, self.box) - radius[i] - radius[j]
            tolerance = overlap_tolerance * 2.0 * np.minimum(radius[i], radius[j])
            worst = int(np.argmin(gap))
            moving = self.mobile[i] | self.mobile[j]
            if moving[worst] and gap[worst] < -tolerance[worst]:
                a, b = int(i[worst]), int(j[worst])
                raise InitialStateError(
                    f"initial grains {a} at {position[a]} and {b} at {position[b]} overlap by "
                    f"{-gap[worst]:.3e} m ({-gap[worst] / (2 * min(radius[a], radius[b])):.2%} of d)"
                )
        for w in self.box.walls:
            normal = np.asarray(w.normal) / np.linalg.norm(w.normal)
            depth = radius - (position - np.asarray(w.point)) @ normal
            depth[~self.mobile] = -np.inf
            if depth.max() > overlap_tolerance * 2.0 * radius.min():
                bad = int(np.argmax(depth))
                raise InitialStateError(
                    f"initial grain {bad} at {position[bad]} penetrates the wall through {w.point} by {depth[bad]:.3e} m"
                )

    def _refuse_leaving_motion(self, what: str, *, vectors=(), spins=(), error=InitialStateError) -> None:
        """Refuse what the chosen motion cannot follow exactly instead of dropping a part of it."""
        if self.motion.leaves(vectors, spins):
            raise error(
                f"{what} leaves the motion {self.motion_name!r}, which needs {self.motion.requirement}; "
                f"known motions: {', '.join(motions.names())}"
            )

    def _check_motion(self, particles: ParticleSet, gravity) -> None:
        self._refuse_leaving_motion("the grains' state", vectors=[particles.position, particles.velocity], spins=[particles.angular_velocity])
        self._refuse_leaving_motion("the gravity", vectors=[gravity])
        self._refuse_leaving_motion("a wall normal", vectors=[w.normal for w in self.box.walls])

    def set_added_mass(self, added_mass: np.ndarray) -> None:
        """Translational inertia m + m_a [kg] per grain (the fluid a grain must accelerate with it,
        m_a = C_A ρ_f V_p); forces, gravity and the rotation keep the grain's own mass. Fixed
        grains stay fixed."""
        added = np.asarray(added_mass, dtype=np.float64).reshape(self.count)
        if np.any(added < 0) or not np.all(np.isfinite(added)):
            raise ValueError("added mass must be finite and not negative")
        self.inverse_mass.assign(np.where(self.mobile, 1.0 / (self.mass + added), 0.0))

    def set_external_force(self, force: np.ndarray) -> None:
        """Apply a constant extra force [N] to each grain, shape (N, 3), from the next step on."""
        force = np.asarray(force, dtype=np.float64).reshape(self.count, 3)
        self._refuse_leaving_motion("an external force", vectors=[force], error=ValueError)
        self.external_force.assign(force)
        self.update_body_forces()

    def update_body_forces(self) -> None:
        """Combine gravity, the settling drag and the fluid's inputs (``external_force``,
        ``drag_coefficient``, ``fluid_velocity``) into what the force kernel reads; call after
        writing any of them."""
        self._body_force_launch.launch()

    def _new_lists(self, capacity: int):
        """(partner counts, partners, tangential springs, rolling springs) of a list of ``capacity``."""
        d = self.device
        return (
            wp.zeros(self.count, dtype=wp.int32, device=d),
            wp.zeros(self.count * capacity, dtype=wp.int32, device=d),
            wp.zeros(self.count * capacity, dtype=vec3, device=d),
            wp.zeros(self.count * capacity if self.rolling_springs else 1, dtype=vec3, device=d),
        )

    def _lists(self) -> tuple:
        return self.neighbor_count, self.neighbors, self.history, self.rolling_history

    def _allocate_lists(self, capacity: int) -> None:
        """The current list and a spare of the same capacity that the next build writes into."""
        self.neighbor_count, self.neighbors, self.history, self.rolling_history = self._new_lists(capacity)
        self._spare_lists = self._new_lists(capacity)
        self._build_launch = None

    def _list_build(self, capacity: int, target):
        """The recorded launch that builds the list from the current one into ``target``."""
        return wp.launch(
            kernels.build_neighbor_list,
            dim=self.threads,
            inputs=[
                self._grid.id, self.x, self.radius, self.fixed, self.skin, self.search_radius,
                self.domain, self.wall_point, self.wall_normal,
                self.neighbor_count, self.neighbors, self.history, self.rolling_history, self.capacity, capacity,
            ],
            outputs=[*target, self.near_walls, self.x_reference, self._most_neighbors, self.per_thread],
            device=self.device,
            record_cmd=True,
        )

    def build_neighbor_list(self) -> None:
        """Rebuild the Verlet list into the spare buffers, carrying contact histories over, and
        copy it back (so that a recorded step keeps pointing at it); if a grain has more partners
        than the capacity, grow both and build again."""
        self._grid.build(self.x, self.search_radius)
        capacity = self.capacity
        spare = self._spare_lists
        if self._build_launch is None:
            self._build_launch = self._list_build(capacity, spare)
        build = self._build_launch
        while True:
            self._most_neighbors.zero_()
            build.launch()
            most = int(self._most_neighbors.numpy()[0])
            if most <= capacity:
                break
            capacity = max(2 * capacity, most)
            spare = self._new_lists(capacity)
            build = self._list_build(capacity, spare)
        self.rebuilds += 1
        self._counters.zero_()
        if capacity == self.capacity:
            for current, built in zip(self._lists(), spare):
                wp.copy(current, built)
            return
        self.capacity = capacity
        self.neighbor_count, self.neighbors, self.history, self.rolling_history = spare
        self._spare_lists = self._new_lists(capacity)
        self._build_launch = None
        if self._recorded_dt is not None:
            # the recorded launches point at the old lists: record them again, mid-call too
            self._record(self._recorded_dt)

    def _record(self, dt: float) -> None:
        """Record the two launches of a step and the step loop's graph, once per dt and list size."""
        d = self.device
        if self._half_step_dt is not None and self._half_step_dt != dt:
            # re-centre the half-step velocities on the new step
            self._shift_velocities(0.5 * self._half_step_dt, self.v, self.omega)
            self._shift_velocities(-0.5 * dt, self.v, self.omega)
            self._half_step_dt = dt
        self._kick_drift_launch = wp.launch(
            self._kick_drift_kernel,
            dim=self.threads,
            inputs=[
                self.x, self.v, self.omega, self.force, self.torque, self.inverse_mass,
                self.inverse_inertia, self.x_reference, 0.5 * self.skin, self.domain, dt,
            ],
            outputs=[self._counters, self.image, self.per_thread],
            device=d,
            record_cmd=True,
        )
        self._force_launch = wp.launch(
            self._force_kernel,
            dim=self.threads,
            inputs=[
                self.x, self.v, self.omega, self.radius, self.contact_inverse_mass, self.contact_inverse_inertia,
                self.body_force, self.linear_drag, self.spin_drag,
                self.neighbor_count, self.neighbors, self.history, self.capacity,
                self.near_walls, self.wall_point, self.wall_normal, self.wall_history,
                self.rolling_history, self.wall_rolling_history, self.contact.parameters(), self.wall_contact.parameters(), self.domain, dt,
            ],
            outputs=[self.force, self.torque, self.per_thread],
            device=d,
            record_cmd=True,
        )
        if self._coupling is not None:
            _, every, clock = self._coupling

            def count_coupled(valid):
                return wp.launch(kernels.count_coupled_step, dim=1, inputs=[valid, every, dt],
                                 outputs=[self.coupled_steps, clock, self._fluid_due], device=d, record_cmd=True)

            # in the loop a step counts once its force is evaluated; on the host it always is
            self._count_in_loop = count_coupled(self._list_valid)
            self._count_on_host = count_coupled(self._one)
        self._recorded_dt = dt
        self._graph = None
        if self.capture:
            try:
                self._graph = self._capture_steps()
            except RuntimeError as error:
                if d.is_cpu:
                    raise
                # a driver without graph support must not stop a run: launch step by step
                warnings.warn(f"recording the step loop on {d} failed ({error}); launching kernel by kernel", stacklevel=3)
                self.capture = False

    def _capture_steps(self):
        """Record the step loop: while steps are left, drift, and evaluate the forces unless the
        list must first be rebuilt, which ends the loop (the host rebuilds and goes on)."""
        d = self.device
        start = wp.launch(kernels.start_steps, dim=1, inputs=[self._counters], outputs=[self._go], device=d, record_cmd=True)
        count = wp.launch(
            kernels.count_step, dim=1, inputs=[self._counters], outputs=[self._list_valid, self._go], device=d, record_cmd=True
        )

        def one_step():
            self._kick_drift_launch.launch()
            count.launch()
            wp.capture_if(self._list_valid, self._force_launch.launch)
            if self._coupling is not None:
                self._count_in_loop.launch()
                wp.capture_if(self._fluid_due, self._coupling[0])

        wp.capture_begin(device=d)
        try:
            start.launch()
            wp.capture_while(self._go, one_step)
        finally:
            graph = wp.capture_end(device=d)
        return graph

    # --- stepping -----------------------------------------------------------------------------

    def compute_forces(self, dt: float) -> None:
        """Evaluate forces at the current state and turn the velocities into half-step ones;
        needed once before the first step (a restart loads forces and velocities instead)."""
        if self._recorded_dt != dt:
            self._record(dt)
        self.force.zero_()
        self.torque.zero_()
        self._force_launch.launch()
        if self._half_step_dt is None:
            self._shift_velocities(-0.5 * dt, self.v, self.omega)
            self._half_step_dt = dt

    def step(self, dt: float, steps: int = 1) -> None:
        """Advance ``steps`` velocity-Verlet steps of size ``dt`` [s]."""
        if self._half_step_dt is None:
            self.compute_forces(dt)
        if self._recorded_dt != dt:
            self._record(dt)
        if self._graph is None:
            for _ in range(steps):
                self._kick_drift_launch.launch()
                if self._read_counters()[0]:
                    self.build_neighbor_list()
                self._force_launch.launch()
                self._finish_coupled_step()
            return
        while steps > 0:
            # the device counts in int32
            batch = min(steps, MAX_STEPS_PER_REPLAY)
            self._write_steps_left(batch)
            wp.capture_launch(self._graph)
            rebuild, left = self._read_counters()
            steps -= batch - left
            if rebuild:
                # the loop stopped after a drift: finish that step with a new list
                self.build_neighbor_list()
                self._force_launch.launch()
                self._finish_coupled_step()
                steps -= 1

    def couple(self, fluid_step, every: int, clock) -> None:
        """Run ``fluid_step()``, recorded launches of a fluid, after every ``every``-th step's force
        evaluation, inside the recorded step loop (so a coupled run replays one graph between
        list rebuilds, with no host in the loop), with ``clock[0]`` first set to that step's time
        n Δt. n counts in ``coupled_steps``, which the caller sets (a restart's step number);
        the fluid's launches must be recorded before the next step records the loop."""
        self._coupling = (fluid_step, int(every), clock)
        self._recorded_dt = None

    def _finish_coupled_step(self) -> None:
        """Count a step the host finished itself (not in a recorded loop) and run the coupled
        fluid if it is due."""
        if self._coupling is None:
            return
        self._count_on_host.launch()
        due = self._fluid_due_host if self._fluid_due_host is not None else self._fluid_due.numpy()
        if due[0]:
            self._coupling[0]()

    def _shift_velocities(self, half_dt: float, v_out, omega_out) -> None:
        wp.launch(
            kernels.half_kick,
            dim=self.count,
            inputs=[self.v, self.omega, self.force, self.torque, self.inverse_mass, self.inverse_inertia, half_dt],
            outputs=[v_out, omega_out],
            device=self.device,
        )

    def _full_step_velocities(self):
        if self._half_step_dt is None:
            return self.v, self.omega
        self._shift_velocities(0.5 * self._half_step_dt, self._v_full, self._omega_full)
        return self._v_full, self._omega_full

    def _read_counters(self) -> tuple[int, int]:
        counters = self._counters_host if self._counters_host is not None else self._counters.numpy()
        return int(counters[0]), int(counters[1])

    def _write_steps_left(self, steps: int) -> None:
        if self._counters_host is not None:
            self._counters_host[1] = steps
        else:
            self._counters_staging.numpy()[:] = (0, steps)
            wp.copy(self._counters, self._counters_staging)

    # --- checks -------------------------------------------------------------------------------

    def critical_contact_time(self) -> float:
        """Shortest contact duration of any pair the grains can form [s] (grain–grain with the two
        lightest mobile grains, grain–fixed grain, grain–wall)."""
        order = np.argsort(self.mass[self.mobile])
        masses, radii = self.mass[self.mobile][order], 0.5 * self.diameter[self.mobile][order]
        if len(masses) == 0:
            return math.inf
        law, wall = self.contact, self.wall_contact
        other = 1 if len(masses) > 1 else 0
        pairs = [(law, effective_mass(masses[0], masses[other]), radii[0] * radii[other] / (radii[0] + radii[other]))]
        if (~self.mobile).any():
            pairs.append((law, effective_mass(masses[0]), 0.5 * radii[0]))
        if self.box.walls:
            pairs.append((wall, effective_mass(masses[0]), radii[0]))
        return min(c.duration(m, r) for c, m, r in pairs)

    def check_time_step(self, dt: float, steps_per_contact: float = 20.0) -> None:
        """Refuse a dt that resolves the shortest contact in fewer than ``steps_per_contact`` steps."""
        t_c = self.critical_contact_time()
        if dt * steps_per_contact > t_c:
            raise TimeStepError(
                f"time step {dt:.3e} s resolves the shortest contact (t_c = {t_c:.3e} s, from the "
                f"normal stiffness and the lightest grain's mass) in {t_c / dt:.1f} steps; at least "
                f"{steps_per_contact:g} are needed: use dt <= {t_c / steps_per_contact:.3e} s"
            )

    def check_health(self, dt: float, time: float, iteration: int, max_overlap: float) -> None:
        """Stop on NaN, on an overlap beyond ``max_overlap`` × d, on a grain above the domain, or
        on grains moving more than half the skin in one step (the list could then miss contacts)."""
        x, v = self.x.numpy(), self.v.numpy()
        finite = np.isfinite(x).all(axis=1) & np.isfinite(v).all(axis=1)
        if not finite.all():
            bad = np.flatnonzero(~finite)
            i = int(bad[0])
            # through a shared fluid one bad grain spoils the others within a fluid step
            others = f"; {bad.size - 1} other grains too" if bad.size > 1 else ""
            raise InstabilityError(
                f"t = {time:.6g} s (step {iteration}): grain {i} has a non-finite state "
                f"(position {x[i]}, velocity {v[i]}){others}",
                time=time, iteration=iteration, quantity="NaN", index=i,
            )
        overlap = self.overlaps()
        i = int(np.argmax(overlap))
        if overlap[i] > max_overlap:
            raise InstabilityError(
                f"t = {time:.6g} s (step {iteration}): runaway overlap {overlap[i]:.3f} d at grain "
                f"{i} (position {x[i]}), above the limit {max_overlap} d: the contact is too soft "
                f"for the impact speed, or dt too large",
                time=time, iteration=iteration, quantity="overlap", index=i,
            )
        outside = self.mobile & (x[:, 2] > self.box.height)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise InstabilityError(
                f"t = {time:.6g} s (step {iteration}): grain {i} at z = {x[i, 2]:.4g} m has left the "
                f"domain (height {self.box.height} m)",
                time=time, iteration=iteration, quantity="position", index=i,
            )
        speed = np.linalg.norm(v, axis=1)
        i = int(np.argmax(speed))
        if speed[i] * dt > 0.5 * self.skin:
            raise InstabilityError(
                f"t = {time:.6g} s (step {iteration}): grain {i} moves {speed[i] * dt:.3e} m per "
                f"step (speed {speed[i]:.3g} m/s), more than half the neighbour skin",
                time=time, iteration=iteration, quantity="speed", index=i,
            )

    # --- diagnostics and state ----------------------------------------------------------------

    def overlaps(self) -> np.ndarray:
        """Largest overlap of each grain with a listed partner or a wall now, as a fraction of the
        smaller diameter (0 where it touches nothing); a pair is reported at its lower index."""
        wp.launch(
            kernels.overlap_ratio,
            dim=self.count,
            inputs=[
                self.x, self.radius, self.neighbor_count, self.neighbors, self.capacity,
                self.near_walls, self.wall_point, self.wall_normal, self.domain,
            ],
            outputs=[self._overlap_ratio],
            device=self.device,
        )
        return self._overlap_ratio.numpy().copy()

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy of the mobile grains [J]."""
        v, w = (array.numpy() for array in self._full_step_velocities())
        inertia = 0.4 * self.mass * (0.5 * self.diameter) ** 2
        m = self.mobile
        return float(
            0.5 * np.sum(self.mass[m] * np.sum(v[m] ** 2, axis=1))
            + 0.5 * np.sum(inertia[m] * np.sum(w[m] ** 2, axis=1))
        )

    def set_body_force(self, gravity: tuple[float, float, float], background_damping: float, spin_damping: float = 0.0) -> None:
        """Body acceleration g [m/s²], settling rate c [1/s] (drag −c m v) and spin settling rate
        (−c I ω) from the next step on."""
        self.gravity = tuple(float(g) for g in gravity)
        self.background_damping = float(background_damping)
        self.spin_damping = float(spin_damping)
        self.spin_drag.assign(self.spin_damping * self._inertia)
        self._gravity.assign(np.array([self.gravity]))
        self._background_damping.assign(np.array([self.background_damping]))
        self.update_body_forces()

    def contacts(self, rolling: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pairs (i, j) with a live tangential spring and that spring ξ [m]; ``rolling``: those with
        a live rolling spring and its torque M_k [N m] (the "epsd" rolling model)."""
        count = self.neighbor_count.numpy()
        neighbors = self.neighbors.numpy().reshape(self.count, self.capacity)
        history = (self.rolling_history if rolling else self.history).numpy().reshape(self.count, self.capacity, 3)
        slot = np.arange(self.capacity)[None, :] < count[:, None]
        live = slot & np.any(history != 0.0, axis=2)
        i, k = np.nonzero(live)
        return i.astype(np.int32), neighbors[i, k].astype(np.int32), history[i, k]

    def set_contacts(self, i: np.ndarray, j: np.ndarray, history: np.ndarray, rolling: bool = False) -> None:
        """Load tangential (or ``rolling``) springs saved by :meth:`contacts` into the current list."""
        if len(i) == 0:
            return
        wp.launch(
            kernels.set_contact_history,
            dim=len(i),
            inputs=[
                wp.array(np.asarray(i, np.int32), dtype=wp.int32, device=self.device),
                wp.array(np.asarray(j, np.int32), dtype=wp.int32, device=self.device),
                wp.array(np.asarray(history, np.float64).reshape(-1, 3), dtype=vec3, device=self.device),
                self.neighbor_count, self.neighbors, self.capacity,
            ],
            outputs=[self.rolling_history if rolling else self.history],
            device=self.device,
        )

    _STATE = (
        "x", "v", "omega", "force", "torque", "x_reference", "neighbor_count", "neighbors", "history", "wall_history",
        "near_walls", "external_force", "drag_coefficient", "fluid_velocity", "image",
    )
    _ROLLING_STATE = ("rolling_history", "wall_rolling_history")  # only where the rolling model keeps springs

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything a bit-for-bit restart needs, as host arrays."""
        state = {name: getattr(self, name).numpy().copy() for name in self._STATE}
        if self.rolling_springs:
            state.update({name: getattr(self, name).numpy().copy() for name in self._ROLLING_STATE})
        state["capacity"] = np.array(self.capacity)
        state["half_step_dt"] = np.array(np.nan if self._half_step_dt is None else self._half_step_dt)
        state["gravity"] = np.array(self.gravity)
        state["background_damping"] = np.array(self.background_damping)
        state["spin_damping"] = np.array(self.spin_damping)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        if state["x"].shape[0] != self.count:
            raise InitialStateError(
                f"checkpoint holds {state['x'].shape[0]} grains, the case {self.count}"
            )
        self.capacity = int(state["capacity"])
        self._allocate_lists(self.capacity)
        self._recorded_dt = None  # the recorded step pointed at the lists just replaced
        names = self._STATE + (self._ROLLING_STATE if self.rolling_springs else ())
        missing = [name for name in names if name not in state]
        if missing:
            raise InitialStateError(f"checkpoint lacks {', '.join(missing)}: it was written with another rolling model")
        for name in names:
            target = getattr(self, name)
            wp.copy(target, wp.array(state[name], dtype=target.dtype, device=self.device))
        self.set_body_force(tuple(state["gravity"]), float(state["background_damping"]), float(state.get("spin_damping", 0.0)))
        half_step_dt = float(state["half_step_dt"])
        self._half_step_dt = None if math.isnan(half_step_dt) else half_step_dt

    def positions(self) -> np.ndarray:
        return self.x.numpy().copy()

    def images(self) -> np.ndarray:
        """How many times each grain has crossed x = L (negative: x = 0): x + image L is unwrapped."""
        return self.image.numpy().copy()

    def velocities(self) -> np.ndarray:
        """Full-step grain velocities [m/s]."""
        return self._full_step_velocities()[0].numpy().copy()

    def angular_velocities(self) -> np.ndarray:
        """Full-step angular velocities [rad/s]."""
        return self._full_step_velocities()[1].numpy().copy()


def _pair_distance(position: np.ndarray, i: np.ndarray, j: np.ndarray, box: Box) -> np.ndarray:
    dx = position[j] - position[i]
    if box.periodic_x:
        dx[:, 0] -= box.length_x * np.round(dx[:, 0] / box.length_x)
    if box.periodic_y:
        dx[:, 1] -= box.length_y * np.round(dx[:, 1] / box.length_y)
    return np.linalg.norm(dx, axis=1)


def _close_pairs(position: np.ndarray, radius: np.ndarray, box: Box, gap: float) -> np.ndarray:
    """Host-side pairs (i < j) whose surfaces are closer than ``gap``, by sorting into cells in x,
    y and z (one cell in y for the slice); used once at set-up, not in the time loop."""
    cell = 2.0 * radius.max() + gap
    keys = np.floor(position / cell).astype(np.int64)
    wrap = [max(1, int(box.length_x // cell)) if box.periodic_x else None, max(1, int(box.length_y // cell)) if box.periodic_y else None, None]
    for axis, period in enumerate(wrap):
        if period:
            keys[:, axis] %= period
        else:  # from 1, so that the neighbour cells −1 and +1 stay inside the span
            keys[:, axis] -= keys[:, axis].min() - 1
    span = keys.max(axis=0) + 3

    def flat(k):
        return (k[:, 2] * span[1] + k[:, 1]) * span[0] + k[:, 0]

    order = np.argsort(flat(keys), kind="stable")
    sorted_flat = flat(keys)[order]
    found = []
    for dz in (-1, 0, 1):
        for dy in (-1, 0, 1) if box.periodic_y or np.ptp(position[:, 1]) > 0 else (0,):
            for dxc in (-1, 0, 1):
                shifted = keys + np.array([dxc, dy, dz])
                for axis, period in enumerate(wrap):
                    if period:
                        shifted[:, axis] %= period
                target = flat(shifted)
                lo = np.searchsorted(sorted_flat, target, side="left")
                hi = np.searchsorted(sorted_flat, target, side="right")
                counts = hi - lo
                if counts.sum() == 0:
                    continue
                i = np.repeat(np.arange(len(position)), counts)
                starts = np.repeat(lo, counts)
                offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
                j = order[starts + offsets]
                found.append(np.stack([i, j], axis=1))
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = np.concatenate(found)
    pairs = pairs[pairs[:, 0] < pairs[:, 1]]
    pairs = np.unique(pairs, axis=0)
    close = _pair_distance(position, pairs[:, 0], pairs[:, 1], box) < radius[pairs[:, 0]] + radius[pairs[:, 1]] + gap
    return pairs[close]
