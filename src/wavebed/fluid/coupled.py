"""Grains and a fluid stepped together: the coupling of :class:`wavebed.dem.model.GranularModel`
with any fluid discretisation (:class:`wavebed.fluid.interface.FluidDiscretisation`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from wavebed.fluid.interface import DecomposedFluid, FluidDiscretisation


class GrainsOfARun:
    """What output writers read of a coupled run, from its grains (``self.granular``)."""

    granular: Any

    count = property(lambda self: self.granular.count)
    mobile = property(lambda self: self.granular.mobile)
    diameter = property(lambda self: self.granular.diameter)
    box = property(lambda self: self.granular.box)

    def positions(self):
        return self.granular.positions()

    def images(self):
        return self.granular.images()

    def velocities(self):
        return self.granular.velocities()

    def angular_velocities(self):
        return self.granular.angular_velocities()


class CoupledModel(GrainsOfARun):
    """Grains and a fluid stepped together (MODEL.md §3–§4): the in-bed grid (``FluidModel``) or
    the water column (:class:`wavebed.fluid.column.ColumnModel`), which share this interface:
    ``attach(granular)``, ``update_porosity(keep_old=)``, ``set_time``, ``prepare``/``advance(dt)``,
    ``exchange()``, ``momentum_exchange(granular)``, ``check_health``, ``state_dict``.

    Every ``fluid_every`` grain steps: ε and ū_p are rebuilt from the grains, the fluid takes one
    step of fluid_every × Δt with the grains' drag implicit, and the exchange samples the new
    fluid at every grain: u_f, −V_p ∇p' and the drag coefficient c_i, whose reaction it spreads
    onto the fluid for its next step. Every grain step, each grain feels c_i (u_f − u_p) with its
    own current velocity, inside the grain force kernel. At each exchange the momentum the grains
    receive is exactly what the fluid gives up.

    The fluid step and the exchange run inside the grains' step loop (``GranularModel.couple``):
    replayed in the same recorded graph when the grain model records its steps
    (``GranularModel.capture``), with the same results to the bit."""

    def __init__(self, granular, fluid: FluidDiscretisation, *, fluid_every: int = 1):
        self.granular = granular
        self.fluid = fluid
        self.fluid_every = int(fluid_every)
        self.iteration = 0  # grain steps taken; the time is iteration × dt, as in the Simulation
        self.dt = 0.0
        self._started = False
        self._coupled_dt: float | None = None

    @property
    def time(self) -> float:
        return self.iteration * self.dt


    @property
    def _decomposed(self) -> bool:
        """Grains spread over MPI ranks (wavebed.parallel): the fluid is attached to the rank's own
        model, again at every rebuild, and sums its deposits over the ranks."""
        return hasattr(self.granular, "companions")

    @property
    def _ranked_fluid(self) -> DecomposedFluid:
        if not isinstance(self.fluid, DecomposedFluid):
            raise TypeError(f"{type(self.fluid).__name__} cannot couple to grains spread over ranks")
        return self.fluid

    def _record(self) -> None:
        if self._decomposed:
            g, fluid = self.granular, self._ranked_fluid
            fluid.reduce = g.sum_over_ranks
            if fluid not in g.companions:
                g.companions.append(fluid)
            fluid.attach(g.local)
        else:
            self.fluid.attach(self.granular)

    def _exchange(self) -> None:
        """Sample the fluid at every grain (at the time the fluid's clock holds); the exchange
        writes the grains' body forces too."""
        self.fluid.exchange()

    def _fluid_step(self) -> None:
        """ε from the grains, a fluid step to the clock's time, the exchange: all launches (what
        the grains' step loop runs every fluid_every steps: ``GranularModel.couple``)."""
        self.fluid.update_porosity()
        self.fluid.advance(self.fluid_every * self.dt)
        self._exchange()

    def compute_forces(self, dt: float) -> None:
        self.dt = dt
        if not self._started:
            self._record()
            self.fluid.set_time(self.time)
            self.fluid.update_porosity(keep_old=False)
            self._exchange()
            self._started = True
        self.granular.compute_forces(dt)

    def step(self, dt: float, steps: int = 1) -> None:
        if not self._started:
            self.compute_forces(dt)
        g = self.granular
        self.dt = dt
        if self._coupled_dt != dt:
            # the fluid's launches are recorded before the grains' loop records them
            self.fluid.prepare(self.fluid_every * dt)
            g.couple(self._fluid_step, self.fluid_every, self.fluid.clock)
            self._set_coupled_steps()
            self._coupled_dt = dt
        g.step(dt, steps)
        self.iteration += steps

    def _set_coupled_steps(self) -> None:
        """The grains' loop counts steps on the device from here on (it sets the fluid's clock)."""
        self.granular.coupled_steps.assign(np.array([self.iteration], dtype=np.int64))

    def momentum_exchange(self) -> tuple[np.ndarray, np.ndarray]:
        """(drag of the fluid on the grains, drag of the grains on the fluid) [N] at the last exchange."""
        return self.fluid.momentum_exchange(self.granular)

    def check_health(self, dt: float, time: float, iteration: int, max_overlap: float) -> None:
        self.granular.check_health(dt, time, iteration, max_overlap)
        self.fluid.check_health(self.fluid_every * dt, time, iteration)

    def kinetic_energy(self) -> float:
        return self.granular.kinetic_energy()

    def snapshot(self, *, state: bool = False):
        """What writers read (see :meth:`wavebed.parallel.grains.DecomposedGranularModel.snapshot`):
        the grains gathered from the ranks beside the fluid, which every rank holds whole."""
        if not self._decomposed:
            return self
        return CoupledSnapshot(self.granular.snapshot(), self.fluid, self.state_dict() if state else None)

    def _fluid_state(self) -> dict[str, np.ndarray]:
        state = self.fluid.state_dict()
        if self._decomposed:
            for name in self._ranked_fluid.grain_arrays():
                if name in state:
                    state[name] = self.granular.gather(state[name])
        return state

    def state_dict(self) -> dict[str, np.ndarray]:
        state = {f"grains/{k}": v for k, v in self.granular.state_dict().items()}
        state.update({f"fluid/{k}": v for k, v in self._fluid_state().items()})
        state["coupling/iteration"] = np.array(self.iteration)
        state["coupling/dt"] = np.array(self.dt)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.granular.load_state_dict({k.removeprefix("grains/"): v for k, v in state.items() if k.startswith("grains/")})
        # attach before loading the fluid: attaching makes the fluid's per-grain state (the
        # column's velocity fluctuations), which the checkpoint then fills
        if not self._started:
            self._record()
        self._started = True
        fluid = {k.removeprefix("fluid/"): v for k, v in state.items() if k.startswith("fluid/")}
        if self._decomposed:
            for name in self._ranked_fluid.grain_arrays():
                if name in fluid:
                    fluid[name] = self.granular.local_part(fluid[name])
        self.fluid.load_state_dict(fluid)
        self.iteration = int(state["coupling/iteration"])
        self._set_coupled_steps()
        self.dt = float(state["coupling/dt"])


class CoupledSnapshot(GrainsOfARun):
    """A decomposed coupled run as its writers read it: the gathered grains and the fluid."""

    def __init__(self, grains, fluid, state):
        self.granular, self.fluid, self._state = grains, fluid, state

    def state_dict(self) -> dict[str, np.ndarray]:
        if self._state is None:
            raise RuntimeError("this snapshot was taken without the state (snapshot(state=True) for a checkpoint)")
        return self._state
