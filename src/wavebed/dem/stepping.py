"""How the grain model steps: velocity Verlet in its leapfrog form, two kernels a step, the steps between
rebuilds replayed from a recorded graph (see :mod:`wavebed.dem.model`)."""

from __future__ import annotations

import warnings

import warp as wp

from wavebed.dem import kernels
from wavebed.dem.motion import motions
from wavebed.devices import record_launch
from wavebed.physics.contact import (
    ContactLaw,
    make_contact_law,
    normal_models,
    rolling_models,
)

vec3 = wp.vec3d


_FORCE_KERNELS: dict[tuple[str, str, str, str], object] = {}


_KICK_DRIFT_KERNELS: dict[str, object] = {}


MAX_STEPS_PER_REPLAY = 2**30
"""Steps one replay of the recorded loop may take (its counter is an int32 on the device)."""


def force_kernel(law: ContactLaw, motion: str = "plane", ordered: bool = False):
    """The compiled force kernel of a contact law, a motion and an order of the sums (one per combination)."""
    key = (law.normal, law.damping, law.tangential, law.rolling, motion, ordered)
    if key not in _FORCE_KERNELS:
        _FORCE_KERNELS[key] = kernels.make_force_kernel(
            make_contact_law(*key[:3]), normal_models[law.normal].function, rolling_models[law.rolling], motions[motion], ordered
        )
    return _FORCE_KERNELS[key]


def kick_drift_kernel(motion: str = "plane"):
    """The compiled leapfrog kernel of a motion."""
    if motion not in _KICK_DRIFT_KERNELS:
        _KICK_DRIFT_KERNELS[motion] = kernels.make_kick_drift_kernel(motions[motion])
    return _KICK_DRIFT_KERNELS[motion]


class RecordedLaunches(tuple):
    """Recorded launches run one after another by ``launch()`` (the force evaluation's two kernels)."""

    def launch(self) -> None:
        for recorded in self:
            recorded.launch()


class RecordedSteps:
    """The steps of :class:`~wavebed.dem.model.GranularModel`: the kernels of a step recorded once, the steps between
    neighbour-list rebuilds replayed from a graph, a coupled fluid's step inside that loop."""

    def _record(self, dt: float) -> None:
        """Record the two launches of a step and the step loop's graph, once per dt and list size."""
        d = self.device
        if self._half_step_dt is not None and self._half_step_dt != dt:
            # re-centre the half-step velocities on the new step
            self._shift_velocities(0.5 * self._half_step_dt, self.v, self.omega)
            self._shift_velocities(-0.5 * dt, self.v, self.omega)
            self._half_step_dt = dt
        self._kick_drift_launch = record_launch(
            self._kick_drift_kernel,
            dim=self.threads,
            inputs=[
                self.x, self.v, self.omega, self.force, self.torque, self.inverse_mass,
                self.inverse_inertia, self.x_reference, 0.5 * self.skin, self.domain, dt, self.owned,
            ],
            outputs=[self._counters, self.image, self.per_thread],
            device=d,
        )
        forces = record_launch(
            self._force_kernel,
            dim=self.threads,
            inputs=[
                self.x, self.v, self.omega, self.radius, self.contact_inverse_mass, self.inverse_inertia,
                self.body_force, self.linear_drag, self.spin_drag if self.spin_damping else self._no_spin_drag,
                self.neighbor_count, self.neighbors, self.history, self.capacity, self.spring_flags,
                self.near_walls, self.wall_point, self.wall_normal, self.wall_history,
                self.rolling_history, self.wall_rolling_history, self.contact.parameters(), self.wall_contact.parameters(), self.domain, dt,
                self.owned,
            ],
            outputs=[self.force, self.torque, self.per_thread],
            device=d,
        )
        # the unordered kernel adds into the accumulators, the ordered one writes them
        clear = () if self.ordered_sums else (
            record_launch(kernels.clear_forces, dim=self.count, inputs=[self.force, self.torque], device=d),)
        self._force_launch = RecordedLaunches((*clear, forces))
        if self._coupling is not None:
            _, every, clock = self._coupling

            def count_coupled(valid):
                return record_launch(kernels.count_coupled_step, dim=1, inputs=[valid, every, dt],
                                 outputs=[self.coupled_steps, clock, self._fluid_due], device=d)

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
        start = record_launch(kernels.start_steps, dim=1, inputs=[self._counters], outputs=[self._go], device=d)
        count = record_launch(
            kernels.count_step, dim=1, inputs=[self._counters], outputs=[self._list_valid, self._go], device=d)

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
        """(v, ω) at the current time, in arrays of their own: made when asked (a snapshot, a
        health check), so that the state streamed every step holds only the half-step ones."""
        if self._half_step_dt is None:
            return self.v, self.omega
        v_full, omega_full = wp.empty_like(self.v), wp.empty_like(self.omega)
        self._shift_velocities(0.5 * self._half_step_dt, v_full, omega_full)
        return v_full, omega_full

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
