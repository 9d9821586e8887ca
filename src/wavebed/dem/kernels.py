"""Warp kernels of the grain model: neighbour list, contact forces, velocity-Verlet integration.

Every kernel runs unchanged on the CPU and on CUDA. The force and integration kernels are
generated per motion (:mod:`wavebed.dem.motion`: in the x–z plane or in space) and the force
kernel per contact law too (:func:`make_force_kernel`), so that the law's sub-models and the
motion's vector types are inlined at compile time.

Each kernel thread handles ``per_thread`` consecutive grains: 1 on a GPU, a few dozen on the CPU,
where Warp runs threads one after another and a thread's set-up costs as much as a contact.

Conventions: with ordered sums the neighbour list is full: each grain lists every partner, sorted
by the partners' global ids (``gid``), and sums its own contact forces in that order, writing them
without atomics. A pair is evaluated from both sides; the contact laws are odd in (n, v_rel, ξ), so
the two forces are exact negatives (Newton's third law to the bit) and each side keeps its own
spring, the other's negative. The force on a grain is then a function of its partners' states
alone, not of how the grains are numbered, stored or spread over ranks and GPU threads: a
decomposed run gives the serial run's numbers to the bit (:mod:`wavebed.parallel`). The faster
unordered kernel (``time.ordered_sums = false``) evaluates each pair once instead, with atomics,
and its list is half: a grain lists only the partners it evaluates (:func:`computes_pair`), in the
same order, and keeps the pair's one spring. Only the first ``owned`` grains are
stepped; the rest are ghosts, copies of grains another rank owns. Positions are wrapped into [0, L)
in a periodic x, and every pair distance uses the minimum image, which needs L > 2 × cut-off
(checked by the model).
"""

from __future__ import annotations

from typing import Any

import warp as wp

from wavebed.physics.contact import ContactParameters

f64 = wp.float64
vec3 = wp.vec3d

# Forward-only kernels (no adjoints to build) at -O3: Warp's CPU default is -O2.
MODULE_OPTIONS = {"enable_backward": False, "optimization_level": 3}
wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class Domain:
    """The periodic box seen by the kernels."""

    length_x: wp.float64  # periodic length in x [m]
    periodic_x: wp.int32  # 1 if x is periodic
    length_y: wp.float64  # periodic width in y [m] (3D beds)
    periodic_y: wp.int32  # 1 if y is periodic


@wp.func
def nearest_image(d: f64, length: f64):
    """d − L round(d/L), by comparisons: for two wrapped positions (or a wrapped one and a ghost
    shifted by one period), |d| < 1.5 L, so round(d/L) is −1, 0 or 1 and this is the same number
    to the bit, without the division (the leapfrog kernel at 10⁵ grains: 11.0 → 8.4 ns a grain)."""
    half = f64(0.5) * length
    return wp.where(d >= half, d - length, wp.where(d <= -half, d + length, d))


FLAGGED_SLOTS = 31
"""Slots of a row whose spring is flagged in the bits of one int32 a grain (``spring_flags``);
a slot beyond them is always taken to hold one (read, and cleared if it does)."""


@wp.func
def slot_flag(k: wp.int32):
    """The bit of slot k in a grain's ``spring_flags`` (none beyond ``FLAGGED_SLOTS``)."""
    return wp.where(k < FLAGGED_SLOTS, 1 << k, 0)


@wp.func
def may_hold_spring(flags: wp.int32, k: wp.int32):
    """Whether slot k may hold a spring that is not zero: its flag is set, or it is not flagged.
    A contact that has ended is cleared only then, so the springs of partners out of contact
    (most of those a settled grain lists; every one in a loose bed) are not even read: the force
    kernel of a falling 10⁵-grain bed, whose rows no longer pass through the cache every step,
    went from 44–51 to 30 ns a grain."""
    return k >= FLAGGED_SLOTS or ((flags >> k) & 1) != 0


@wp.func
def holds_spring(spring: vec3):
    """Whether a spring is not zero."""
    return spring[0] != f64(0.0) or spring[1] != f64(0.0) or spring[2] != f64(0.0)


@wp.func
def clear_spring(springs: wp.array(dtype=vec3), slot: wp.int32):
    """Zero the spring of a contact that has ended, writing only one that is not zero already: the
    slots of partners out of contact are then only read, not written back every step (the force
    kernel of a settled 3D bed: 211 → 188 ns a grain)."""
    if holds_spring(springs[slot]):
        springs[slot] = vec3(f64(0.0))


@wp.func
def row_flags(history: wp.array(dtype=vec3), rolling_history: wp.array(dtype=vec3), row: wp.int32, listed: wp.int32):
    """The ``spring_flags`` of a row's first ``listed`` slots: a slot is flagged when its tangential
    or rolling spring (where ``rolling_history`` is as long as ``history``) is not zero."""
    springs = rolling_history.shape[0] == history.shape[0]
    flags = int(0)
    for k in range(listed):
        held = holds_spring(history[row + k])
        if springs:
            held = held or holds_spring(rolling_history[row + k])
        if held:
            flags = flags | slot_flag(k)
    return flags


@wp.kernel
def flag_springs(
    count: wp.array(dtype=wp.int32),
    history: wp.array(dtype=vec3),
    rolling_history: wp.array(dtype=vec3),
    capacity: wp.int32,
    spring_flags: wp.array(dtype=wp.int32),
):
    """Each grain's ``spring_flags`` from its row, after the host has written springs (a restart,
    a rank's arrivals)."""
    i = wp.tid()
    spring_flags[i] = row_flags(history, rolling_history, i * capacity, wp.min(count[i], capacity))


@wp.func
def minimum_image(dx: vec3, domain: Domain):
    """The periodic image of a separation, in stored 3-vectors (x, y, z)."""
    if domain.periodic_x != 0:
        dx[0] = nearest_image(dx[0], domain.length_x)
    if domain.periodic_y != 0:
        dx[1] = nearest_image(dx[1], domain.length_y)
    return dx


@wp.func
def computes_pair(i: wp.int32, j: wp.int32, owned: wp.int32):
    """Whether i's thread evaluates the pair (i, j): the lower global id does (the owned grains
    are stored in global-id order, so the lower index), and a grain always does its pairs with
    ghosts (the ghost's own side is evaluated on its owner's rank)."""
    return i < j or j >= owned


@wp.kernel
def build_neighbor_list(
    grid: wp.uint64,
    x: wp.array(dtype=vec3),
    radius: wp.array(dtype=f64),
    fixed: wp.array(dtype=wp.int32),
    gid: wp.array(dtype=wp.int32),
    owned: wp.int32,
    skin: f64,
    search_radius: f64,
    domain: Domain,
    wall_point: wp.array(dtype=vec3),
    wall_normal: wp.array(dtype=vec3),
    capacity: wp.int32,
    scratch_neighbors: wp.array(dtype=wp.int32),
    scratch_history: wp.array(dtype=vec3),
    scratch_rolling: wp.array(dtype=vec3),
    count: wp.array(dtype=wp.int32),
    neighbors: wp.array(dtype=wp.int32),
    history: wp.array(dtype=vec3),
    rolling_history: wp.array(dtype=vec3),
    near_walls: wp.array(dtype=wp.int32),
    x_reference: wp.array(dtype=vec3),
    most_neighbors: wp.array(dtype=wp.int32),
    spring_flags: wp.array(dtype=wp.int32),
    per_thread: wp.int32,
    half: wp.int32,
):
    """Verlet list of the ``owned`` grains: every j within R_i + R_j + skin (owned or ghost), or
    with ``half`` only those i evaluates (:func:`computes_pair`: the unordered kernel's list),
    sorted by ``gid``, built in place over the previous list, each pair's tangential history
    (and its rolling spring, where the rolling model keeps one: ``rolling_history`` as long as
    ``neighbors``, else a placeholder) carried over and its slot flagged (``spring_flags``);
    not both fixed.

    A grain's list is its own row of ``capacity`` slots, so it can be rebuilt in place: the new
    partners and the old row's springs wait in the thread's row of the scratch arrays (one row a
    thread, not a grain: on the CPU a few kB), and no second list is kept. A grain with more
    partners than ``capacity`` keeps its old row and is reported through ``most_neighbors``, so
    the caller can widen the rows and build again; nothing is dropped silently.
    The walls a mobile grain is within the skin of go into the bits of ``near_walls``: it cannot
    reach any other before the next rebuild, so the force kernel looks at no other."""
    first = wp.tid() * per_thread
    scratch = wp.tid() * capacity
    springs = rolling_history.shape[0] == neighbors.shape[0]
    for i in range(first, wp.min(first + per_thread, owned)):
        xi = x[i]
        x_reference[i] = xi
        n = int(0)
        shifts_x = int(0)
        if domain.periodic_x != 0:
            shifts_x = 1
        shifts_y = int(0)
        if domain.periodic_y != 0:
            shifts_y = 1
        for sy in range(-shifts_y, shifts_y + 1):
            for s in range(-shifts_x, shifts_x + 1):
                shift = vec3(f64(float(s)) * domain.length_x, f64(float(sy)) * domain.length_y, f64(0.0))
                centre = xi + shift
                # only images that can reach the domain are searched
                if s != 0 and (centre[0] < -search_radius or centre[0] > domain.length_x + search_radius):
                    continue
                if sy != 0 and (centre[1] < -search_radius or centre[1] > domain.length_y + search_radius):
                    continue
                query = wp.hash_grid_query(grid, centre, search_radius)
                j = int(0)
                while wp.hash_grid_query_next(query, j):
                    if j == i:
                        continue
                    if half != 0 and not computes_pair(i, j, owned):
                        continue
                    if fixed[i] != 0 and fixed[j] != 0:
                        continue
                    # the unwrapped distance to this image decides, so a partner is taken from one image only
                    gap = wp.length(x[j] - centre) - radius[i] - radius[j]
                    if gap < skin:
                        if n < capacity:
                            scratch_neighbors[scratch + n] = j
                        n += 1
        wp.atomic_max(most_neighbors, 0, n)
        if n > capacity:
            continue
        # insertion sort by the partners' global ids: the order the force kernel sums in
        for a in range(1, n):
            moving = scratch_neighbors[scratch + a]
            b = a - 1
            while b >= 0:
                if gid[scratch_neighbors[scratch + b]] < gid[moving]:
                    break
                scratch_neighbors[scratch + b + 1] = scratch_neighbors[scratch + b]
                b -= 1
            scratch_neighbors[scratch + b + 1] = moving
        row = i * capacity
        listed = wp.min(count[i], capacity)
        for k in range(listed):
            scratch_history[scratch + k] = history[row + k]
            if springs:
                scratch_rolling[scratch + k] = rolling_history[row + k]
        # each new slot takes its partner's spring from the old row (whose partners are still in
        # place), then the partners are written; unused slots are cleared, so a list's content is
        # a function of the positions alone
        for k in range(capacity):
            carried = vec3(f64(0.0))
            carried_spring = vec3(f64(0.0))
            if k < n:
                j = scratch_neighbors[scratch + k]
                for m in range(listed):
                    if neighbors[row + m] == j:
                        carried = scratch_history[scratch + m]
                        if springs:
                            carried_spring = scratch_rolling[scratch + m]
            history[row + k] = carried
            if springs:
                rolling_history[row + k] = carried_spring
        spring_flags[i] = row_flags(history, rolling_history, row, n)
        for k in range(capacity):
            neighbors[row + k] = wp.where(k < n, scratch_neighbors[scratch + k], 0)
        count[i] = n
        near = int(0)
        if fixed[i] == 0:
            for w in range(wall_point.shape[0]):
                if wp.dot(xi - wall_point[w], wall_normal[w]) - radius[i] < skin:
                    near = near | (1 << w)
        near_walls[i] = near


@wp.struct
class BodyForces:
    """What the force kernel reads of the forces on a grain that are not contacts, and what they
    are made of besides the fluid's inputs (``set_body_force``). Gravity g and the settling rate c
    are one-element arrays, so that changing them needs no new launch (a recorded graph keeps
    working)."""

    mass: wp.array(dtype=f64)
    fixed: wp.array(dtype=wp.int32)
    gravity: wp.array(dtype=vec3)
    background_damping: wp.array(dtype=f64)
    body_force: wp.array(dtype=vec3)  # F_0 [N]
    linear_drag: wp.array(dtype=f64)  # λ [kg/s]


@wp.func
def set_body_force(bodies: BodyForces, i: wp.int32, external_force: vec3, drag_coefficient: f64, fluid_velocity: vec3):
    """The forces on grain i that are not contacts, F = m g − c m v + F_ext + c_i (u_f − v), as
    F = F_0 − λ v with F_0 = m g + F_ext + c_i u_f [N] and λ = c m + c_i [kg/s]: constant between
    fluid steps, so the force kernel reads two numbers per grain instead of five. Zero on fixed
    grains. A fluid's exchange calls it with the inputs it has just made, saving a pass."""
    if bodies.fixed[i] != 0:
        bodies.body_force[i] = vec3(f64(0.0))
        bodies.linear_drag[i] = f64(0.0)
    else:
        bodies.body_force[i] = bodies.mass[i] * bodies.gravity[0] + external_force + drag_coefficient * fluid_velocity
        bodies.linear_drag[i] = bodies.background_damping[0] * bodies.mass[i] + drag_coefficient


@wp.kernel
def combine_body_forces(
    bodies: BodyForces,
    external_force: wp.array(dtype=vec3),
    drag_coefficient: wp.array(dtype=f64),
    fluid_velocity: wp.array(dtype=vec3),
    per_thread: wp.int32,
):
    """``set_body_force`` on every grain from its inputs. ``per_thread`` grains a thread, as the
    force kernel: on the CPU a thread each would cost more than the sums."""
    first = wp.tid() * per_thread
    for i in range(first, wp.min(first + per_thread, external_force.shape[0])):
        set_body_force(bodies, i, external_force[i], drag_coefficient[i], fluid_velocity[i])


@wp.kernel
def clear_forces(force: wp.array(dtype=vec3), torque: wp.array(dtype=vec3)):
    """Zero the accumulators the unordered force kernel (``make_force_kernel(ordered=False)``) adds into."""
    i = wp.tid()
    force[i] = vec3(f64(0.0))
    torque[i] = vec3(f64(0.0))


def make_force_kernel(contact_law, normal_law, rolling_model, motion, ordered: bool):
    """Force and torque on every grain from its contacts, the walls and the body forces, computed
    in the local types of ``motion`` (a :class:`wavebed.dem.motion.Motion`); ``normal_law`` gives
    the normal spring's secant k_n = F_el/δ and ``rolling_model`` (a registered
    :data:`wavebed.physics.contact.rolling_models` entry) the rolling resistance, whose spring,
    if it keeps one, lives in ``rolling_history`` beside the tangential one.

    ``ordered`` (``GranularModel(ordered_sums=True)``): each grain evaluates every pair of its own
    and sums them in its slots' order, its partners' global ids, without atomics (each pair is
    evaluated from both sides; the laws are odd, so the two are exact negatives, and each side
    keeps its own spring), so that a grain's force does not depend on where its partners are
    stored. Otherwise the list is half: each pair is listed and evaluated once, by its lower index
    (:func:`computes_pair`), which keeps the pair's spring in its slot, and its reaction is added to
    the partner with atomics (the accumulators zeroed first: :func:`clear_forces`): about half the
    cost in a dense bed, the last bits then depending on the order the threads run in."""
    local, stored = motion.local, motion.stored
    local_spin, stored_spin = motion.local_spin, motion.stored_spin
    spin_cross, moment = motion.spin_cross, motion.moment
    zero_spin = motion.zero_spin
    rolling = rolling_model.function(motion.spin_length)
    rolling_spring = rolling_model.history

    @wp.func
    def roll(spring_stored: vec3, w_rel: Any, f: Any, n: Any, delta: f64, r_eff: f64, inertia_eff: f64, p: ContactParameters, dt: f64):
        """(the rolling torque on i of one contact (grain or wall), its new spring, stored) from the
        spring kept where the model keeps one; k_n is the normal spring's secant F_el/δ."""
        spring = zero_spin()
        if wp.static(rolling_spring):
            spring = local_spin(spring_stored)
        k_n = wp.static(normal_law)(delta, p, r_eff) / delta
        torque, spring = rolling(w_rel, spring, wp.dot(f, n), k_n, r_eff, inertia_eff, p, dt)
        return torque, stored_spin(spring)

    @wp.kernel(module="unique", module_options=MODULE_OPTIONS)
    def compute_forces(
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        omega: wp.array(dtype=vec3),
        radius: wp.array(dtype=f64),
        inverse_mass: wp.array(dtype=f64),
        inverse_inertia: wp.array(dtype=f64),
        body_force: wp.array(dtype=vec3),
        linear_drag: wp.array(dtype=f64),
        spin_drag: wp.array(dtype=f64),
        count: wp.array(dtype=wp.int32),
        neighbors: wp.array(dtype=wp.int32),
        history: wp.array(dtype=vec3),
        capacity: wp.int32,
        spring_flags: wp.array(dtype=wp.int32),
        near_walls: wp.array(dtype=wp.int32),
        wall_point: wp.array(dtype=vec3),
        wall_normal: wp.array(dtype=vec3),
        wall_history: wp.array(dtype=vec3),
        rolling_history: wp.array(dtype=vec3),
        wall_rolling_history: wp.array(dtype=vec3),
        grain_contact: ContactParameters,
        wall_contact: ContactParameters,
        domain: Domain,
        dt: f64,
        owned: wp.int32,
        force: wp.array(dtype=vec3),
        torque: wp.array(dtype=vec3),
        per_thread: wp.int32,
    ):
        first = wp.tid() * per_thread
        for i in range(first, wp.min(first + per_thread, owned)):
            xi = local(x[i])
            ri = radius[i]
            vi = local(v[i])
            wi = local_spin(omega[i])
            # drag with the grain's own current velocity; F_0 and λ held from the last fluid step
            fi = local(body_force[i]) - linear_drag[i] * vi
            ti = zero_spin()
            # a placeholder when no spin is damped: the array then stays out of the cache
            if spin_drag.shape[0] == v.shape[0]:
                ti -= spin_drag[i] * wi
            flags = spring_flags[i]
            held = int(0)
            for k in range(count[i]):
                slot = i * capacity + k
                j = neighbors[slot]
                rj = radius[j]
                dx = local(minimum_image(x[j] - x[i], domain))
                distance = wp.length(dx)
                delta = ri + rj - distance
                if delta > f64(0.0):
                    n = dx * (f64(1.0) / distance)
                    # contact-point velocity of i relative to j: v_i − v_j + (R_i ω_i + R_j ω_j) × n
                    v_rel = vi - local(v[j]) + spin_cross(ri * wi + rj * local_spin(omega[j]), n)
                    # the pair's R* and m* (a fixed partner has no inverse mass)
                    r_eff = ri * rj / (ri + rj)
                    m_eff = f64(1.0) / (inverse_mass[i] + inverse_mass[j])
                    f, xi_new = contact_law(delta, n, v_rel, local(history[slot]), grain_contact, r_eff, m_eff, dt)
                    history[slot] = stored(xi_new)
                    held = held | slot_flag(k)
                    fi += f
                    arm = moment(n, f)
                    ti += ri * arm
                    if wp.static(not ordered):
                        wp.atomic_sub(force, j, stored(f))
                        wp.atomic_add(torque, j, stored_spin(rj * arm))
                    if grain_contact.rolling_friction > f64(0.0):
                        inertia_eff = f64(1.0) / (inverse_inertia[i] + inverse_inertia[j])
                        rolled, spring = roll(rolling_history[slot], wi - local_spin(omega[j]), f, n, delta, r_eff, inertia_eff, grain_contact, dt)
                        ti += rolled
                        if wp.static(not ordered):
                            wp.atomic_sub(torque, j, stored_spin(rolled))
                        if wp.static(rolling_spring):
                            rolling_history[slot] = spring
                elif may_hold_spring(flags, k):
                    clear_spring(history, slot)
                    if wp.static(rolling_spring):
                        clear_spring(rolling_history, slot)
            if held != flags:
                spring_flags[i] = held
            near = near_walls[i]
            if near != 0:
                for w in range(wall_point.shape[0]):
                    if (near >> w) & 1 != 0:
                        slot = i * wall_point.shape[0] + w
                        wn = local(wall_normal[w])
                        delta = ri - wp.dot(xi - local(wall_point[w]), wn)
                        if delta > f64(0.0):
                            n = -wn
                            v_rel = vi + spin_cross(ri * wi, n)
                            f, xi_new = contact_law(delta, n, v_rel, local(wall_history[slot]), wall_contact, ri, f64(1.0) / inverse_mass[i], dt)
                            wall_history[slot] = stored(xi_new)
                            fi += f
                            ti += ri * moment(n, f)
                            if wall_contact.rolling_friction > f64(0.0):
                                rolled, spring = roll(wall_rolling_history[slot], wi, f, n, delta, ri, f64(1.0) / inverse_inertia[i], wall_contact, dt)
                                ti += rolled
                                if wp.static(rolling_spring):
                                    wall_rolling_history[slot] = spring
                        else:
                            clear_spring(wall_history, slot)
                            if wp.static(rolling_spring):
                                clear_spring(wall_rolling_history, slot)
            if wp.static(ordered):
                force[i] = stored(fi)
                torque[i] = stored_spin(ti)
            else:
                wp.atomic_add(force, i, stored(fi))
                wp.atomic_add(torque, i, stored_spin(ti))

    return compute_forces


def make_kick_drift_kernel(motion):
    """The leapfrog kernel of ``motion``: kick, drift, periodic wrap, rebuild flag."""
    local, stored = motion.local, motion.stored
    local_spin, stored_spin = motion.local_spin, motion.stored_spin

    @wp.kernel(module="unique", module_options=MODULE_OPTIONS)
    def kick_drift(
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        omega: wp.array(dtype=vec3),
        force: wp.array(dtype=vec3),
        torque: wp.array(dtype=vec3),
        inverse_mass: wp.array(dtype=f64),
        inverse_inertia: wp.array(dtype=f64),
        x_reference: wp.array(dtype=vec3),
        half_skin: f64,
        domain: Domain,
        dt: f64,
        owned: wp.int32,
        rebuild: wp.array(dtype=wp.int32),
        image: wp.array(dtype=wp.int32),
        per_thread: wp.int32,
    ):
        """One leapfrog step of the half-step velocities, v(t+Δt/2) = v(t−Δt/2) + Δt F(t)/m,
        and the drift x(t+Δt) = x(t) + Δt v(t+Δt/2) (velocity Verlet with its two half kicks
        merged); then wrap into the periodic box, flag a neighbour-list rebuild once any grain
        has moved half the skin. The forces are left for the force kernel to overwrite."""
        first = wp.tid() * per_thread
        for i in range(first, wp.min(first + per_thread, owned)):
            vi = local(v[i]) + dt * inverse_mass[i] * local(force[i])
            v[i] = stored(vi)
            omega[i] = stored_spin(local_spin(omega[i]) + dt * inverse_inertia[i] * local_spin(torque[i]))
            xs = stored(local(x[i]) + dt * vi)
            if domain.periodic_x != 0:
                # a grain moves far less than L per step, so one shift wraps it; the image count
                # keeps its unwrapped x for transport and trajectories
                if xs[0] >= domain.length_x:
                    xs[0] = xs[0] - domain.length_x
                    image[i] = image[i] + 1
                elif xs[0] < f64(0.0):
                    xs[0] = xs[0] + domain.length_x
                    image[i] = image[i] - 1
            if domain.periodic_y != 0:
                if xs[1] >= domain.length_y:
                    xs[1] = xs[1] - domain.length_y
                elif xs[1] < f64(0.0):
                    xs[1] = xs[1] + domain.length_y
            x[i] = xs
            moved = minimum_image(xs - x_reference[i], domain)
            if wp.dot(moved, moved) > half_skin * half_skin:
                rebuild[0] = 1

    return kick_drift


@wp.kernel
def start_steps(counters: wp.array(dtype=wp.int32), go: wp.array(dtype=wp.int32)):
    """Enter the step loop of a recorded graph if steps remain (``counters[1]``)."""
    go[0] = wp.where(counters[1] > 0, 1, 0)


@wp.kernel
def count_step(counters: wp.array(dtype=wp.int32), list_valid: wp.array(dtype=wp.int32), go: wp.array(dtype=wp.int32)):
    """After a drift: the force may use the current list unless a grain has moved half the skin
    (``counters[0]``, set by the drift); a step is counted once its force can be evaluated, and
    the loop stops when none remain or the list must be rebuilt on the host first."""
    valid = wp.where(counters[0] == 0, 1, 0)
    list_valid[0] = valid
    counters[1] = counters[1] - valid
    go[0] = wp.where(counters[1] > 0, valid, 0)


@wp.kernel
def count_coupled_step(
    valid: wp.array(dtype=wp.int32),
    every: wp.int64,
    dt: f64,
    steps: wp.array(dtype=wp.int64),
    clock: wp.array(dtype=f64),
    due: wp.array(dtype=wp.int32),
):
    """After a step whose force was evaluated (``valid[0]``): count it in ``steps[0]``; after
    every ``every``-th the coupled fluid is due (``due[0]``), at that step's time n Δt, written to
    ``clock[0]`` as the host would compute it (one rounding)."""
    if valid[0] == 0:
        due[0] = 0
        return
    n = steps[0] + wp.int64(1)
    steps[0] = n
    if n % every == 0:
        due[0] = 1
        clock[0] = f64(n) * dt
    else:
        due[0] = 0


@wp.kernel
def overlap_ratio(
    x: wp.array(dtype=vec3),
    radius: wp.array(dtype=f64),
    count: wp.array(dtype=wp.int32),
    neighbors: wp.array(dtype=wp.int32),
    capacity: wp.int32,
    near_walls: wp.array(dtype=wp.int32),
    wall_point: wp.array(dtype=vec3),
    wall_normal: wp.array(dtype=vec3),
    domain: Domain,
    ratio: wp.array(dtype=f64),
):
    """Largest overlap of each grain with a listed partner or a wall, as a fraction of the
    smaller diameter: a diagnostic for the health check, not needed by the step. Each pair's
    overlap goes to both of its grains (a half list names the pair in one row), so ``ratio``
    starts at zero."""
    i = wp.tid()
    xi = x[i]
    ri = radius[i]
    worst = f64(0.0)
    for k in range(count[i]):
        j = neighbors[i * capacity + k]
        delta = ri + radius[j] - wp.length(minimum_image(x[j] - xi, domain))
        pair = delta / (f64(2.0) * wp.min(ri, radius[j]))
        worst = wp.max(worst, pair)
        wp.atomic_max(ratio, j, pair)
    near = near_walls[i]
    for w in range(wall_point.shape[0]):
        if (near >> w) & 1 != 0:
            worst = wp.max(worst, (ri - wp.dot(xi - wall_point[w], wall_normal[w])) / (f64(2.0) * ri))
    wp.atomic_max(ratio, i, worst)


@wp.kernel
def half_kick(
    v: wp.array(dtype=vec3),
    omega: wp.array(dtype=vec3),
    force: wp.array(dtype=vec3),
    torque: wp.array(dtype=vec3),
    inverse_mass: wp.array(dtype=f64),
    inverse_inertia: wp.array(dtype=f64),
    half_dt: f64,
    v_out: wp.array(dtype=vec3),
    omega_out: wp.array(dtype=vec3),
):
    """v_out = v + (Δt/2) F/m: from full-step to half-step velocities (half_dt = −Δt/2) or back
    (half_dt = +Δt/2)."""
    i = wp.tid()
    v_out[i] = v[i] + half_dt * inverse_mass[i] * force[i]
    omega_out[i] = omega[i] + half_dt * inverse_inertia[i] * torque[i]


@wp.kernel
def set_contact_history(
    pair_i: wp.array(dtype=wp.int32),
    pair_j: wp.array(dtype=wp.int32),
    pair_history: wp.array(dtype=vec3),
    count: wp.array(dtype=wp.int32),
    neighbors: wp.array(dtype=wp.int32),
    capacity: wp.int32,
    history: wp.array(dtype=vec3),
):
    """Put saved springs, tangential or rolling, into grain i's slot of each pair (i, j): the one
    direction given (a full list holds the other side's spring, its negative, in j's slots)."""
    c = wp.tid()
    i = pair_i[c]
    for k in range(count[i]):
        if neighbors[i * capacity + k] == pair_j[c]:
            history[i * capacity + k] = pair_history[c]
