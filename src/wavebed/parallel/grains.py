"""The grain model over MPI ranks: each rank owns the grains in its sub-box of a process grid
(:mod:`wavebed.parallel.decomposition`) and steps them with a :class:`GranularModel` of its owned
grains and its ghosts, the grains its neighbours own within a ghost layer around its sub-box.

Every step the owners send their ghosts' positions and velocities forward. The ghost layer reaches
``GHOST_LAYER_SKINS`` skins beyond the neighbour search (the cut-off plus skin), so most
neighbour-list rebuilds (when any grain anywhere has moved half the skin) are each rank's own, over
the grains it holds. Only once a grain has moved half that extra width since the last
redistribution do the grains that left a sub-box move to their new owner with their contact springs
(tangential and rolling, and those with the walls), and the ghosts are chosen again. Each grain
sums its contacts in the order of its partners' global ids (:mod:`wavebed.dem.kernels`), so a
decomposed run gives the serial run's numbers to the bit, on any number of ranks, whenever its
grains were redistributed.

What a writer reads (positions, velocities, the state of a checkpoint) is gathered to every rank in
global-id order, as the serial model has it, so that the files and the checkpoints do not depend on
how many ranks wrote them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import warp as wp

from wavebed.dem.bodies import INITIAL_OVERLAP_TOLERANCE, Box, ParticleSet
from wavebed.dem.health import HealthChecks
from wavebed.dem.model import GranularModel
from wavebed.dem.neighbors import INITIAL_NEIGHBOR_CAPACITY
from wavebed.dem.state import SLOT_STATE, SavedState, read_scalar_state, scalar_state
from wavebed.dem.motion import motions
from wavebed.errors import InitialStateError, InstabilityError
from wavebed.parallel.decomposition import ProcessGrid, choose_grid
from wavebed.physics.contact import ContactLaw
from wavebed.devices import record_launch

vec3 = wp.vec3d

GRAIN_STATE = (
    "x", "v", "omega", "force", "torque", "image", "inverse_mass", "external_force", "drag_coefficient",
    "fluid_velocity", "body_force", "linear_drag", "spin_drag",
)
"""The per-grain arrays of the local model that move with a grain to its new owner (the rest
follow from its global id, or are rebuilt with the list)."""

GHOST_LAYER_SKINS = 4.0
"""How far the ghost layer reaches beyond the neighbour search (the largest diameter plus the
skin), in skins, where the sub-boxes are wide enough. A rank's list rebuilds need no other rank
until some grain has moved half that far since the grains were last redistributed: on
``tunnel-3d`` over 2 ranks the redistributions fall from one a rebuild to one in four
(``docs/parallel.md``, "Redistributions at fewer rebuilds")."""

GHOST_STATE = ("x", "v", "omega")
"""What a ghost's owner sends forward every step: what the force kernel reads of a partner that
changes within a step."""


@wp.kernel
def pack_ghosts(x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), omega: wp.array(dtype=vec3),
                index: wp.array(dtype=wp.int32), buffer: wp.array(dtype=vec3)):
    """The positions and velocities of the owned grains ``index`` that a neighbour sees, three
    vectors a grain."""
    t = wp.tid()
    i = index[t]
    buffer[3 * t] = x[i]
    buffer[3 * t + 1] = v[i]
    buffer[3 * t + 2] = omega[i]


@wp.kernel
def unpack_ghosts(buffer: wp.array(dtype=vec3), first: wp.int32,
                  x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), omega: wp.array(dtype=vec3)):
    """A neighbour's ghosts into their slots, which start at ``first``."""
    t = wp.tid()
    x[first + t] = buffer[3 * t]
    v[first + t] = buffer[3 * t + 1]
    omega[first + t] = buffer[3 * t + 2]


def local_index(global_ids: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """The local slot of each wanted global id in a model holding ``global_ids``, −1 where absent."""
    if len(global_ids) == 0:
        return np.full(len(wanted), -1)
    sorter = np.argsort(global_ids)
    found = sorter[np.minimum(np.searchsorted(global_ids, wanted, sorter=sorter), len(global_ids) - 1)]
    return np.where(global_ids[found] == wanted, found, -1)


def fill_owned(target: wp.array, values: np.ndarray, owned: int) -> None:
    """The first ``owned`` grains' entries of a per-grain array (per grain and wall: (owned, walls, 3))."""
    host = target.numpy()  # a contiguous array's own memory on the CPU; on a GPU a copy, sent back below
    host.reshape((-1,) + np.shape(values)[1:])[:owned] = values
    if not (target.device.is_cpu and target.is_contiguous):
        target.assign(host)


class DecomposedGranularModel(HealthChecks):
    """The grains of a run over the ranks of ``communicator`` (an mpi4py communicator), with the
    interface of :class:`GranularModel` that a simulation and its writers use.

    Every rank is given the whole ``particles`` (from the bed file) and keeps the grains it owns.
    ``ranks_x`` fixes how many ranks go across x (default: the grid with the least ghost traffic);
    the other keywords are :class:`GranularModel`'s. With ``ordered_sums`` (the default here) the
    run is the ordered serial run to the bit on any number of ranks; without, each rank evaluates
    its pairs once with atomics (a pair with a ghost on both ranks), about twice as fast in a dense
    bed, its last bits depending on the rank count. A rank count that cannot tile the box is
    refused before anything runs."""

    def __init__(self, particles: ParticleSet, contact: ContactLaw, box: Box, *, communicator, ranks_x: int | None = None,
                 wall_contact: ContactLaw | None = None, gravity=(0.0, 0.0, -9.81), background_damping: float = 0.0,
                 spin_damping: float = 0.0, skin: float, motion: str = "plane", device: str = "cpu",
                 neighbor_capacity: int = INITIAL_NEIGHBOR_CAPACITY, initial_overlap_tolerance: float = INITIAL_OVERLAP_TOLERANCE, capture: bool = True,
                 ordered_sums: bool = True, ghost_layer_skins: float = GHOST_LAYER_SKINS):
        from mpi4py import MPI

        self._mpi = MPI
        self.comm = communicator
        self.rank, self.size = communicator.rank, communicator.size
        self.contact, self.wall_contact = contact, wall_contact or contact
        self.box, self.skin = box, float(skin)
        self.motion, self.motion_name = motions[motion], motion
        self.device_name = device
        self.count = particles.count
        self.mobile = ~particles.fixed
        self.diameter = particles.diameter.copy()
        self.density = particles.density.copy()
        self.fixed = particles.fixed.copy()
        self.mass = particles.mass
        self.rolling_springs = contact.rolling_spring
        self.walls = len(box.walls)
        self.search_radius = float(particles.diameter.max() + self.skin)
        self.grid: ProcessGrid = choose_grid(
            self.size, box.length_x, box.length_y, periodic_x=box.periodic_x, periodic_y=box.periodic_y,
            halo=self.search_radius, ranks_x=ranks_x,
        )
        self.ghost_halo = self._ghost_halo(float(ghost_layer_skins))
        self._ghost_grid = dataclasses.replace(self.grid, halo=self.ghost_halo)
        self._check_initial_state(particles, initial_overlap_tolerance)
        self._check_motion(particles, gravity)
        self.gravity = tuple(float(g) for g in gravity)
        self.background_damping, self.spin_damping = float(background_damping), float(spin_damping)
        self.capacity = int(neighbor_capacity)
        self.ordered_sums = bool(ordered_sums)
        self.neighbours = self.grid.neighbours(self.rank)
        self._half_step_dt: float | None = None
        self.rebuilds = 0
        self.redistributions = 0
        """Rebuilds at which the grains moved between the ranks and the ghosts were chosen again."""
        self.migrations = 0
        """Grains this rank has handed to another at redistributions."""
        self.companions: list = []
        """Fluids attached to the rank's local model: ``attach(local)`` again at every redistribution, and
        their ``grain_arrays()`` move with the grains."""
        self._coupling = None
        self._recorded = None
        self.coupled_steps = wp.zeros(1, dtype=wp.int64, device="cpu")
        self.run_mean_radius = float(np.mean(0.5 * self.diameter)) if self.count else 0.0
        self.run_largest_radius = float(np.max(0.5 * self.diameter)) if self.count else 0.0
        self._flag = np.zeros(1, np.int32)
        self._any_flag = np.zeros(1, np.int32)
        self._moved, self._most_moved = np.zeros(1), np.zeros(1)
        mine = np.flatnonzero(self.grid.owners(particles.position) == self.rank).astype(np.int32)
        grains = {
            "gid": mine, "x": particles.position[mine], "v": particles.velocity[mine] * self.mobile[mine, None],
            "omega": particles.angular_velocity[mine] * self.mobile[mine, None],
        }
        self._install(grains, self._no_contacts())
        self.rebuilds = 1

    def _ghost_halo(self, skins: float) -> float:
        """How far outside its sub-box a rank keeps ghosts [m]: ``skins`` skins beyond the search
        radius, but no wider than a sub-box along a cut axis, so that ghosts still come from the
        eight neighbours alone."""
        grid = self.grid
        widths = [length / ranks for length, ranks in ((grid.length_x, grid.ranks_x), (grid.length_y, grid.ranks_y)) if ranks > 1]
        return min([self.search_radius + skins * self.skin] + widths)

    # --- the local model -------------------------------------------------------------------------

    def _no_contacts(self) -> dict[str, np.ndarray]:
        empty = np.zeros((0, 3))
        return {"i": np.zeros(0, np.int32), "j": np.zeros(0, np.int32), "spring": empty, "rolling": empty}

    def _install(self, grains: dict[str, np.ndarray], contacts: dict[str, np.ndarray]) -> None:
        """Make the rank's local model of its owned ``grains`` (host arrays by name, with their
        global ids "gid") and the ghosts its neighbours send, and load their springs."""
        order = np.argsort(grains["gid"], kind="stable")
        grains = {name: value[order] for name, value in grains.items()}
        ghosts, sources = self._swap_ghosts(grains)
        gid = np.concatenate([grains["gid"]] + [g["gid"] for g in ghosts])
        x = np.concatenate([grains["x"]] + [g["x"] for g in ghosts])
        v = np.concatenate([grains["v"]] + [g["v"] for g in ghosts])
        omega = np.concatenate([grains["omega"]] + [g["omega"] for g in ghosts])
        particles = ParticleSet(position=x, diameter=self.diameter[gid], density=self.density[gid], fixed=self.fixed[gid],
                                velocity=v, angular_velocity=omega)
        owned = len(grains["gid"])
        local = GranularModel(
            particles, self.contact, self.box, wall_contact=self.wall_contact, gravity=self.gravity,
            background_damping=self.background_damping, spin_damping=self.spin_damping, skin=self.skin,
            motion=self.motion_name, device=self.device_name, capture=False, neighbor_capacity=self.capacity,
            global_ids=gid, owned=owned, check=False, ordered_sums=self.ordered_sums,
        )
        for name in GRAIN_STATE + ("wall_history", "wall_rolling_history"):
            if name in grains and name not in ("x", "v", "omega"):  # the local model starts from those
                fill_owned(getattr(local, name), grains[name], owned)
        missing = None
        for key, rolling in (("spring", False), ("rolling", True)):
            if rolling and not self.rolling_springs:
                continue
            i, j = contacts["i"], contacts["j"]
            if len(i) == 0:
                continue
            li, lj = local_index(gid, i), local_index(gid, j)
            present = lj >= 0
            if not present.all():
                k = int(np.flatnonzero(~present)[0])
                missing = (f"grain {int(i[k])}'s contact partner {int(j[k])} is not within the ghost layer of its new rank: "
                           "it moved more than half the skin between rebuilds", int(i[k]))
                break
            local.set_own_contacts(li.astype(np.int32), lj.astype(np.int32), contacts[key], rolling=rolling)
        self._fail_together(missing)
        if "body_force" not in grains:
            local.update_body_forces()
        local.run_mean_radius, local.run_largest_radius = self.run_mean_radius, self.run_largest_radius
        for k, companion in enumerate(self.companions):
            companion.attach(local)
            for name, target in companion.grain_arrays().items():
                carried = grains.get(f"companion{k}/{name}")
                if carried is not None:
                    fill_owned(target, carried, owned)
        local._half_step_dt = self._half_step_dt
        self.local = local
        self._recorded = None  # the graphs of the model replaced
        self.capacity = local.capacity
        self.owned = owned
        self._installed_at = grains["x"].copy()
        self._plan_ghost_updates(local, sources, [len(g["gid"]) for g in ghosts])

    def _fail_together(self, failure: tuple[str, int] | None) -> None:
        """Raise on every rank what one found wrong ((message, grain) or None), so that none is left
        waiting for the others in the next collective (the lowest failing rank's is told)."""
        self._flag[0] = failure is not None
        self.comm.Allreduce(self._flag, self._any_flag, op=self._mpi.MAX)
        if not self._any_flag[0]:
            return
        found = [f for f in self.comm.allgather(failure) if f is not None]
        if found:
            message, grain = found[0]
            raise InstabilityError(message, time=math.nan, iteration=-1, quantity="migration", index=grain)

    def _swap_ghosts(self, grains: dict[str, np.ndarray]) -> tuple[list[dict[str, np.ndarray]], list[np.ndarray]]:
        """Send each neighbour the owned grains it sees; return what they send (in neighbour
        order) and the indices sent to each."""
        sources = [np.flatnonzero(self._ghost_grid.seen_by(r, grains["x"])).astype(np.int32) for r in self.neighbours]
        outgoing = [{name: grains[name][index] for name in ("gid",) + GHOST_STATE} for index in sources]
        return self._exchange(outgoing), sources

    def _exchange(self, outgoing: list) -> list:
        """Each neighbour's object for each neighbour's object (pickled; at redistributions only)."""
        requests = [self.comm.isend(item, dest=r, tag=11) for r, item in zip(self.neighbours, outgoing)]
        incoming = [self.comm.recv(source=r, tag=11) for r in self.neighbours]
        self._mpi.Request.waitall(requests)
        return incoming

    def _plan_ghost_updates(self, local: GranularModel, sources: list[np.ndarray], received: list[int]) -> None:
        """Record, for this list's lifetime, the packing of what each neighbour sees and the
        unpacking of what each sends (recorded launches: a few µs a step, not a launch's tens)."""
        d = local.device
        self._host = d.is_cpu
        self._send, self._receive = [], []
        for index in sources:
            buffer = wp.zeros(3 * max(len(index), 1), dtype=vec3, device=d)
            pack = None
            if len(index):
                pack = record_launch(pack_ghosts, dim=len(index), inputs=[local.x, local.v, local.omega,
                                 wp.array(index, dtype=wp.int32, device=d)], outputs=[buffer], device=d)
            self._send.append((len(index), pack, buffer, buffer.numpy() if self._host else None))
        first = self.owned
        for count in received:
            buffer = wp.zeros(3 * max(count, 1), dtype=vec3, device=d)
            unpack = None
            if count:
                unpack = record_launch(unpack_ghosts, dim=count, inputs=[buffer, first], outputs=[local.x, local.v, local.omega],
                                   device=d)
            self._receive.append((count, unpack, buffer, buffer.numpy() if self._host else np.empty((3 * max(count, 1), 3))))
            first += count

    def ghost_bytes_per_step(self) -> int:
        """Bytes this rank sends its neighbours every step (72 a ghost: x, v, ω)."""
        return sum(count for count, _, _, _ in self._send) * 9 * 8

    def _update_ghosts(self) -> None:
        """The ghosts' positions and velocities from their owners, now (outside the step graphs)."""
        for _, pack, _, _ in self._send:
            if pack is not None:
                pack.launch()
        self._receive_ghosts()

    def _receive_ghosts(self) -> None:
        """Exchange the packed ghosts with the neighbours and unpack what they sent."""
        self._exchange_ghosts()
        for _, unpack, _, _ in self._receive:
            if unpack is not None:
                unpack.launch()

    def _exchange_ghosts(self) -> None:
        """Send the packed ghosts to each neighbour and receive theirs (through host memory on a GPU)."""
        MPI = self._mpi
        if not self._host:
            wp.synchronize_device(self.local.device)
        requests = [self.comm.Irecv([data, MPI.DOUBLE], source=r, tag=12) for (_, _, _, data), r in zip(self._receive, self.neighbours)]
        staged = []  # a GPU's buffers copied to the host, alive until sent
        for (count, pack, buffer, data), r in zip(self._send, self.neighbours):
            staged.append(data if self._host else buffer.numpy())
            requests.append(self.comm.Isend([staged[-1], MPI.DOUBLE], dest=r, tag=12))
        MPI.Request.Waitall(requests)
        if not self._host:
            for _, _, buffer, data in self._receive:
                buffer.assign(data)

    # --- stepping --------------------------------------------------------------------------------

    def compute_forces(self, dt: float) -> None:
        self.local.compute_forces(dt)
        self._half_step_dt = self.local._half_step_dt
        self._update_ghosts()

    def step(self, dt: float, steps: int = 1) -> None:
        """Advance ``steps`` velocity-Verlet steps of size ``dt`` [s] on every rank together: per
        step a recorded graph of the drift and the ghosts' packing, the exchange with the
        neighbours, and a graph of their unpacking and the forces."""
        if self._half_step_dt is None:
            self.compute_forces(dt)
        for _ in range(steps):
            before, after = self._graphs(dt)
            wp.capture_launch(before)
            self._flag[0] = self.local._read_counters()[0]
            self.comm.Allreduce(self._flag, self._any_flag, op=self._mpi.MAX)
            if self._any_flag[0]:
                if self._left_ghost_layer():
                    self._redistribute()
                else:
                    self._rebuild_in_place()
                self._graphs(dt)
                self.local._force_launch.launch()
            else:
                self._exchange_ghosts()
                wp.capture_launch(after)
            if self._coupling is not None:
                self._count_coupled_step(dt)

    def _left_ghost_layer(self) -> bool:
        """Whether some grain, on any rank, has moved more than half the ghost layer's extra width
        since the grains were last redistributed: a list built now could then miss a partner
        that no rank sent (an owned grain and its partner have each moved at most that far)."""
        margin = 0.5 * (self.ghost_halo - self.search_radius)
        moved = self.local.x.numpy()[: self.owned] - self._installed_at
        for axis, length, periodic in ((0, self.box.length_x, self.box.periodic_x), (1, self.box.length_y, self.box.periodic_y)):
            if periodic:
                moved[:, axis] -= length * np.round(moved[:, axis] / length)
        self._moved[0] = float(np.sqrt(np.max(np.sum(moved**2, axis=1)))) if self.owned else 0.0
        self.comm.Allreduce(self._moved, self._most_moved, op=self._mpi.MAX)
        return bool(self._most_moved[0] >= margin)

    def _rebuild_in_place(self) -> None:
        """A list rebuild over the grains this rank holds, the ghosts (packed by the step's drift)
        brought up to date first."""
        self._receive_ghosts()
        self.local.build_neighbor_list()
        if self.local.capacity != self.capacity:
            self.capacity = self.local.capacity
            self._recorded = None  # the rows were widened: the local model recorded its launches again
        self.rebuilds += 1

    def _graphs(self, dt: float):
        """(drift and pack, unpack and forces) of the local model, recorded once per list and dt."""
        local = self.local
        if local._recorded_dt != dt or self._recorded is None or self._recorded[0] is not local or self._recorded[1] != dt:
            if local._recorded_dt != dt:
                local._record(dt)
                self._half_step_dt = local._half_step_dt
            d = local.device
            wp.capture_begin(device=d)
            try:
                local._kick_drift_launch.launch()
                for _, pack, _, _ in self._send:
                    if pack is not None:
                        pack.launch()
            finally:
                before = wp.capture_end(device=d)
            wp.capture_begin(device=d)
            try:
                for _, unpack, _, _ in self._receive:
                    if unpack is not None:
                        unpack.launch()
                local._force_launch.launch()
            finally:
                after = wp.capture_end(device=d)
            self._recorded = (local, dt, before, after)
        return self._recorded[2], self._recorded[3]

    def couple(self, fluid_step, every: int, clock) -> None:
        """Run ``fluid_step()`` after every ``every``-th step's force evaluation, with ``clock[0]``
        first set to that step's time n Δt (as :meth:`GranularModel.couple`); n counts in
        ``coupled_steps``."""
        self._coupling = (fluid_step, int(every), clock)

    def _count_coupled_step(self, dt: float) -> None:
        fluid_step, every, clock = self._coupling
        counter = self.coupled_steps.numpy()
        counter[0] += 1
        if counter[0] % every == 0:
            clock.assign(np.array([float(counter[0]) * dt]))
            fluid_step()

    def sum_over_ranks(self, arrays) -> None:
        """Each array summed over the ranks, in place (a fluid's deposits of the grains it holds)."""
        for array in arrays:
            values = array.numpy()
            flat = values.reshape(-1)
            self.comm.Allreduce(self._mpi.IN_PLACE, flat, op=self._mpi.SUM)
            if not array.device.is_cpu:
                array.assign(values)

    def local_part(self, values: np.ndarray) -> np.ndarray:
        """A per-grain array of the run, by global id, as the rank's local model holds it."""
        return np.asarray(values)[self.local.global_ids]

    def _redistribute(self) -> None:
        """Move the grains that left their sub-box to their new owners, with their springs, and
        choose the ghosts again (with a neighbour-list rebuild)."""
        grains, contacts = self._owned_state()
        owner = self.grid.owners(grains["x"])
        strays = ~np.isin(owner, [self.rank] + self.neighbours)
        stray = None
        if strays.any():
            k = int(np.flatnonzero(strays)[0])
            stray = (f"grain {int(grains['gid'][k])} at x = {grains['x'][k, 0]:.6g} m crossed more than one sub-box "
                     f"since the grains were last redistributed (from rank {self.rank} into rank {int(owner[k])}'s): it moved "
                     "faster than the list allows", int(grains["gid"][k]))
        self._fail_together(stray)
        leaving = [owner == r for r in self.neighbours]
        outgoing = []
        for goes in leaving:
            carried = np.isin(contacts["i"], grains["gid"][goes])
            outgoing.append(({name: value[goes] for name, value in grains.items()},
                             {name: value[carried] for name, value in contacts.items()}))
        incoming = self._exchange(outgoing)
        stays = owner == self.rank
        self.migrations += int((~stays).sum())
        kept = np.isin(contacts["i"], grains["gid"][stays])
        grains = {name: np.concatenate([value[stays]] + [g[name] for g, _ in incoming]) for name, value in grains.items()}
        contacts = {name: np.concatenate([value[kept]] + [c[name] for _, c in incoming]) for name, value in contacts.items()}
        self._install(grains, contacts)
        self.rebuilds += 1
        self.redistributions += 1

    def _owned_state(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """The owned grains' migrating state and their own springs, by global id."""
        local, owned = self.local, self.owned
        grains = {"gid": local.global_ids[:owned].copy()}
        for name in GRAIN_STATE:
            grains[name] = local.__dict__[name].numpy()[:owned].copy()
        grains["wall_history"] = local.wall_history.numpy().reshape(-1, max(self.walls, 1), 3)[:owned].copy() if self.walls else None
        if self.walls and self.rolling_springs:
            grains["wall_rolling_history"] = local.wall_rolling_history.numpy().reshape(-1, self.walls, 3)[:owned].copy()
        grains = {name: value for name, value in grains.items() if value is not None}
        for k, companion in enumerate(self.companions):
            for name, array in companion.grain_arrays().items():
                grains[f"companion{k}/{name}"] = array.numpy()[:owned].copy()
        return grains, self._own_springs(local)

    def _own_springs(self, local: GranularModel) -> dict[str, np.ndarray]:
        """Each owned grain's live springs, tangential and rolling, keyed by the pair's global ids
        (a pair where only one kind is live has zero for the other)."""
        gid = local.global_ids
        i, j, spring = local.contacts(both_sides=True)
        if not self.rolling_springs:
            return {"i": gid[i], "j": gid[j], "spring": spring, "rolling": np.zeros_like(spring)}
        ri, rj, rolling = local.contacts(rolling=True, both_sides=True)
        tangential_key = gid[i].astype(np.int64) * self.count + gid[j]
        rolling_key = gid[ri].astype(np.int64) * self.count + gid[rj]
        keys = np.union1d(tangential_key, rolling_key)
        springs, rollings = np.zeros((len(keys), 3)), np.zeros((len(keys), 3))
        springs[np.searchsorted(keys, tangential_key)] = spring
        rollings[np.searchsorted(keys, rolling_key)] = rolling
        return {"i": (keys // self.count).astype(np.int32), "j": (keys % self.count).astype(np.int32),
                "spring": springs, "rolling": rollings}

    # --- set-up -------------------------------------------------------------------------------

    def set_body_force(self, gravity, background_damping: float, spin_damping: float = 0.0) -> None:
        self.gravity = tuple(float(g) for g in gravity)
        self.background_damping, self.spin_damping = float(background_damping), float(spin_damping)
        self.local.set_body_force(self.gravity, self.background_damping, self.spin_damping)

    def set_added_mass(self, added_mass: np.ndarray) -> None:
        self.local.set_added_mass(np.asarray(added_mass, np.float64).reshape(self.count)[self.local.global_ids])

    def set_external_force(self, force: np.ndarray) -> None:
        self.local.set_external_force(np.asarray(force, np.float64).reshape(self.count, 3)[self.local.global_ids])

    # --- what writers read, by global id -----------------------------------------------------------

    def gather(self, values: np.ndarray) -> np.ndarray:
        """An array over the owned grains of every rank, in global-id order, on every rank."""
        parts = self.comm.allgather((self.local.global_ids[: self.owned], values[: self.owned]))
        gathered = np.empty((self.count,) + values.shape[1:], values.dtype)
        for gid, part in parts:
            gathered[gid] = part
        return gathered

    def positions(self) -> np.ndarray:
        return self.gather(self.local.x.numpy())

    def images(self) -> np.ndarray:
        return self.gather(self.local.image.numpy())

    def velocities(self) -> np.ndarray:
        return self.gather(self.local._full_step_velocities()[0].numpy())

    def angular_velocities(self) -> np.ndarray:
        return self.gather(self.local._full_step_velocities()[1].numpy())

    def overlaps(self) -> np.ndarray:
        return self.gather(self.local.overlaps())

    def _health_arrays(self):
        return self.gather(self.local.x.numpy()), self.gather(self.local.v.numpy()), self.overlaps()

    def kinetic_energy(self) -> float:
        v, w = self.velocities(), self.angular_velocities()
        inertia = 0.4 * self.mass * (0.5 * self.diameter) ** 2
        m = self.mobile
        return float(0.5 * np.sum(self.mass[m] * np.sum(v[m] ** 2, axis=1)) + 0.5 * np.sum(inertia[m] * np.sum(w[m] ** 2, axis=1)))

    def snapshot(self, *, state: bool = False) -> "GrainSnapshot":
        """What writers read, gathered from every rank by global id (every rank must call it);
        with ``state``, a checkpoint's state too."""
        return GrainSnapshot(
            count=self.count, mobile=self.mobile, diameter=self.diameter, box=self.box,
            position=self.positions(), velocity=self.velocities(), angular_velocity=self.angular_velocities(),
            image=self.images(), state=self.state_dict() if state else None,
        )

    # --- a bed's springs -------------------------------------------------------------------------

    def set_contacts(self, i: np.ndarray, j: np.ndarray, history: np.ndarray, rolling: bool = False) -> None:
        """A bed's springs (pairs by global id, i's spring ξ, j's −ξ): each rank loads its owned grains' side."""
        i, j = np.asarray(i, np.int64), np.asarray(j, np.int64)
        history = np.asarray(history, np.float64).reshape(-1, 3)
        li, lj = local_index(self.local.global_ids, i), local_index(self.local.global_ids, j)
        for a, b, spring in ((li, lj, history), (lj, li, -history)):
            mine = (a >= 0) & (a < self.owned)
            if (b[mine] < 0).any():
                raise InitialStateError("a bed contact's partner lies beyond the ghost layer of its rank: the bed file's springs do not match its grains")
            self.local.set_own_contacts(a[mine].astype(np.int32), b[mine].astype(np.int32), spring[mine], rolling=rolling)

    def set_wall_springs(self, springs: np.ndarray, rolling: bool = False) -> None:
        """The springs of every grain with every wall, (count, walls, 3), by global id."""
        target = self.local.wall_rolling_history if rolling else self.local.wall_history
        values = target.numpy().reshape(-1, self.walls, 3)
        values[: self.owned] = np.asarray(springs).reshape(self.count, self.walls, 3)[self.local.global_ids[: self.owned]]
        target.assign(values.reshape(-1, 3))

    # --- checkpoints: the serial model's layout, on any number of ranks ----------------------------

    def state_dict(self) -> dict[str, np.ndarray]:
        """The state a serial :class:`GranularModel` of the same grains would save, gathered in
        global-id order (its neighbour list with partners by global id): a checkpoint restarts on
        any number of ranks."""
        local, owned = self.local, self.owned
        # the list's arrays come from full_lists, in the layout a checkpoint keeps
        state = {name: self.gather(getattr(local, name).numpy()) for name in SavedState._STATE
                 if name not in SLOT_STATE and name != "neighbor_count"}
        local_count, local_partners, local_springs, local_capacity = local.full_lists()
        capacity = self.comm.allreduce(local_capacity, op=self._mpi.MAX)

        def widened(values, width=(3,)):
            wide = np.zeros((local.count, capacity) + width, values.dtype)
            wide[:, :local_capacity] = values
            return wide

        partners = widened(local_partners, ())
        partners[:owned] = local.global_ids[partners[:owned]]
        count = state["neighbor_count"] = self.gather(local_count)
        state["neighbors"] = np.where(np.arange(capacity)[None, :] < count[:, None], self.gather(partners), 0).reshape(-1)
        state["history"] = self.gather(widened(local_springs["history"])).reshape(-1, 3)
        walls = max(self.walls, 1)
        wall_history = local.wall_history.numpy().reshape(-1, walls, 3) if self.walls else np.zeros((local.count, 0, 3))
        state["wall_history"] = self.gather(wall_history).reshape(-1, 3)
        if self.rolling_springs:
            state["rolling_history"] = self.gather(widened(local_springs["rolling_history"])).reshape(-1, 3)
            wall_rolling = local.wall_rolling_history.numpy().reshape(-1, walls, 3) if self.walls else np.zeros((local.count, 0, 3))
            state["wall_rolling_history"] = self.gather(wall_rolling).reshape(-1, 3)
        state.update(scalar_state(self, capacity))
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Continue from a state in the serial layout (:meth:`state_dict`, or a serial run's
        checkpoint), whatever number of ranks wrote it."""
        if state["x"].shape[0] != self.count:
            raise InitialStateError(f"checkpoint holds {state['x'].shape[0]} grains, the case {self.count}")
        missing = [name for name in ("rolling_history", "wall_rolling_history") if self.rolling_springs and name not in state]
        if missing:
            raise InitialStateError(f"checkpoint lacks {', '.join(missing)}: it was written with another rolling model")
        inverse_mass = self.gather(self.local.inverse_mass.numpy())
        mine = np.flatnonzero(self.grid.owners(state["x"]) == self.rank).astype(np.int32)
        grains = {name: np.asarray(state[name])[mine] for name in
                  ("x", "v", "omega", "force", "torque", "image", "external_force", "drag_coefficient", "fluid_velocity")}
        grains["gid"], grains["inverse_mass"] = mine, inverse_mass[mine]
        if self.walls:
            grains["wall_history"] = np.asarray(state["wall_history"]).reshape(self.count, self.walls, 3)[mine]
            if self.rolling_springs:
                grains["wall_rolling_history"] = np.asarray(state["wall_rolling_history"]).reshape(self.count, self.walls, 3)[mine]
        capacity = int(state["capacity"])
        count = np.asarray(state["neighbor_count"])
        partners = np.asarray(state["neighbors"]).reshape(self.count, capacity)
        listed = np.arange(capacity)[None, :] < count[:, None]
        i, k = np.nonzero(listed)
        j = partners[i, k]
        spring = np.asarray(state["history"]).reshape(self.count, capacity, 3)[i, k]
        rolling = (np.asarray(state["rolling_history"]).reshape(self.count, capacity, 3)[i, k] if self.rolling_springs
                   else np.zeros_like(spring))
        if "full_neighbor_list" not in state:  # an earlier wavebed's half list: each pair from both sides
            i, j = np.concatenate([i, j]), np.concatenate([j, i])
            spring, rolling = np.concatenate([spring, -spring]), np.concatenate([rolling, -rolling])
        live = np.isin(i, mine) & (np.any(spring != 0, axis=1) | np.any(rolling != 0, axis=1))
        contacts = {"i": i[live].astype(np.int32), "j": j[live].astype(np.int32), "spring": spring[live], "rolling": rolling[live]}
        self._half_step_dt, self.gravity, self.background_damping, self.spin_damping = read_scalar_state(state)
        self.capacity = max(self.capacity, capacity)
        self._install(grains, contacts)


class GrainSnapshot:
    """The grains of a decomposed run as its writers read them: gathered host arrays by global id,
    with the accessors of :class:`GranularModel`."""

    def __init__(self, *, count, mobile, diameter, box, position, velocity, angular_velocity, image, state):
        self.count, self.mobile, self.diameter, self.box = count, mobile, diameter, box
        self._position, self._velocity, self._angular_velocity, self._image = position, velocity, angular_velocity, image
        self._state = state

    def positions(self) -> np.ndarray:
        return self._position

    def velocities(self) -> np.ndarray:
        return self._velocity

    def angular_velocities(self) -> np.ndarray:
        return self._angular_velocity

    def images(self) -> np.ndarray:
        return self._image

    def state_dict(self) -> dict[str, np.ndarray]:
        if self._state is None:
            raise RuntimeError("this snapshot was taken without the state (snapshot(state=True) for a checkpoint)")
        return self._state
