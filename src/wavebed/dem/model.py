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

import numpy as np
import warp as wp

from wavebed.dem import kernels
from wavebed.dem.motion import motions
from wavebed.errors import InitialStateError
from wavebed.physics.contact import ContactLaw
from wavebed.dem.bodies import INITIAL_OVERLAP_TOLERANCE, Box, ParticleSet
from wavebed.dem.health import HealthChecks
from wavebed.dem.neighbors import INITIAL_NEIGHBOR_CAPACITY, NeighborLists
from wavebed.dem.state import SavedState
from wavebed.dem.stepping import RecordedSteps, force_kernel, kick_drift_kernel
from wavebed.devices import record_launch, resolve_device

vec3 = wp.vec3d

CPU_GRAINS_PER_THREAD = 64


MAX_WALLS = 31
"""Walls a grain may touch are flagged in the bits of one int32 per grain."""


HASH_GRID_CELLS_PER_GRAIN = 4
"""The neighbour search's hash grid holds at most this many cells a grain (two int32 each, cleared
at every build), and never fewer than 4096."""


def hash_grid_dims(box: Box, positions: np.ndarray, search_radius: float) -> tuple[int, int, int]:
    """Cells of the neighbour search's hash grid along x, y and z, each ``search_radius`` wide: the
    box's length and width, and the height the grains span with a cell to spare at each end. Fewer
    cells than that along an axis fold distant cells onto one (Warp hashes cell indices modulo
    the grid's dims), and a query then walks every grain of each folded column: a 3D tunnel bed
    40 grains deep on a grid as tall as it is long (9 cells) built its list 3.7× slower. Where the
    whole grid would exceed ``HASH_GRID_CELLS_PER_GRAIN`` cells a grain, z folds first, as the
    grains' height is the one extent that changes."""
    cells_x = max(1, min(1024, int(math.ceil(box.length_x / search_radius))))
    cells_y = max(1, min(1024, int(math.ceil(box.length_y / search_radius)))) if box.length_y > 0 else 1
    span = float(np.ptp(positions[:, 2])) if len(positions) else 0.0
    cells_z = int(math.ceil(span / search_radius)) + 2
    most = max(4096, HASH_GRID_CELLS_PER_GRAIN * len(positions))
    return cells_x, cells_y, max(1, min(1024, cells_z, most // (cells_x * cells_y)))


class GranularModel(NeighborLists, RecordedSteps, HealthChecks, SavedState):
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

    global_ids, owned : a rank's part of a decomposed run (:mod:`wavebed.parallel`): the grains'
        ids in the whole run (default 0, 1, ...), which order each grain's sum over its contacts,
        and how many of the grains, the first ones, this model steps (default all); the rest are
        ghosts, whose state the rank's owner writes. ``check=False`` skips the checks of the
        initial state, which that owner has made.
    ordered_sums : each grain sums its contacts in its partners' global-id order (as a rank of a
        decomposed run does, whose numbers are then the serial run's to the bit), at about 1.5–2×
        the force evaluation's cost in a dense bed, over a full neighbour list; ``False``: each pair
        is listed once (a half list) and its reaction added with atomics, in the order the threads run.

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
        neighbor_capacity: int = INITIAL_NEIGHBOR_CAPACITY,
        initial_overlap_tolerance: float = INITIAL_OVERLAP_TOLERANCE,
        global_ids: np.ndarray | None = None,
        owned: int | None = None,
        check: bool = True,
        ordered_sums: bool = False,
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
        self.search_radius = float(np.max(particles.diameter, initial=0.0) + self.skin)
        for axis, periodic, length in (("x", box.periodic_x, box.length_x), ("y", box.periodic_y, box.length_y)):
            if periodic and length <= 2.0 * self.search_radius:
                raise InitialStateError(
                    f"periodic length {length} m in {axis} must exceed twice the neighbour cut-off "
                    f"({self.search_radius} m)"
                )
        if len(box.walls) > MAX_WALLS:
            raise InitialStateError(f"{len(box.walls)} walls given; at most {MAX_WALLS} are supported")
        if check:
            self._check_initial_state(particles, initial_overlap_tolerance)
            self._check_motion(particles, gravity)
        self.owned = self.count if owned is None else int(owned)
        self.ordered_sums = bool(ordered_sums)

        inverse_mass = np.where(particles.fixed, 0.0, 1.0 / self.mass)
        inertia = 0.4 * self.mass * (0.5 * self.diameter) ** 2
        inverse_inertia = np.where(particles.fixed, 0.0, 1.0 / inertia)

        d = self.device
        # launch shape only: on the CPU one thread per grain would cost more set-up than physics
        self.per_thread = 1 if d.is_cuda else CPU_GRAINS_PER_THREAD
        self.threads = -(-self.owned // self.per_thread)
        self.x = wp.array(particles.position, dtype=vec3, device=d)
        self.image = wp.zeros(self.count, dtype=wp.int32, device=d)  # periodic crossings of x = L
        # full-step velocities until the first force evaluation, half-step ones after it
        self.v = wp.array(particles.velocity * self.mobile[:, None], dtype=vec3, device=d)
        self.omega = wp.array(particles.angular_velocity * self.mobile[:, None], dtype=vec3, device=d)
        self._half_step_dt: float | None = None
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
        self.inverse_inertia = wp.array(inverse_inertia, dtype=wp.float64, device=d)
        self.fixed = wp.array(particles.fixed.astype(np.int32), dtype=wp.int32, device=d)
        self.global_ids = np.arange(self.count, dtype=np.int32) if global_ids is None else np.asarray(global_ids, np.int32)
        self.gid = wp.array(self.global_ids, dtype=wp.int32, device=d)
        # a fluid spreads the drag over spheres of the run's mean radius, and the in-bed grid smooths
        # the porosity over the run's largest (a rank's model is told both)
        self.run_mean_radius = float(np.mean(0.5 * self.diameter)) if self.count else 0.0
        self.run_largest_radius = float(np.max(0.5 * self.diameter)) if self.count else 0.0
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
        self._grid = wp.HashGrid(*hash_grid_dims(box, particles.position, self.search_radius), device=d, dtype=wp.float64)
        self._allocate_lists(self.capacity)
        self._force_kernel = force_kernel(contact, motion, self.ordered_sums)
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
        self._body_force_launch = record_launch(
            kernels.combine_body_forces,
            dim=self.threads,
            inputs=[self.body_forces, self.external_force, self.drag_coefficient, self.fluid_velocity, self.per_thread],
            device=d,
        )
        self.spin_drag = wp.zeros(self.count, dtype=wp.float64, device=d)
        self._no_spin_drag = wp.zeros(1, dtype=wp.float64, device=d)
        self.spin_damping = 0.0
        self._inertia = np.where(self.mobile, inertia, 0.0)
        self.set_body_force(gravity, background_damping, spin_damping)
        self.rebuilds = 0
        self.build_neighbor_list()

    # --- set-up -------------------------------------------------------------------------------

    @property
    def half_neighbor_list(self) -> bool:
        """Whether the list is half: the unordered kernel lists each pair once, in the row of the
        grain that evaluates it (``kernels.computes_pair``); the ordered sums need the full list."""
        return not self.ordered_sums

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

    def set_body_force(self, gravity: tuple[float, float, float], background_damping: float, spin_damping: float = 0.0) -> None:
        """Body acceleration g [m/s²], settling rate c [1/s] (drag −c m v) and spin settling rate
        (−c I ω) from the next step on."""
        self.gravity = tuple(float(g) for g in gravity)
        self.background_damping = float(background_damping)
        if (float(spin_damping) == 0.0) != (self.spin_damping == 0.0):
            self._recorded_dt = None  # the force kernel reads the spin drag only where it is damped
        self.spin_damping = float(spin_damping)
        self.spin_drag.assign(self.spin_damping * self._inertia)
        self._gravity.assign(np.array([self.gravity]))
        self._background_damping.assign(np.array([self.background_damping]))
        self.update_body_forces()
