"""Grains and a fluid stepped together: the coupling of :class:`wavebed.dem.model.GranularModel`
with any fluid discretisation (:class:`wavebed.fluid.interface.FluidDiscretisation`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from wavebed.errors import InstabilityError
from wavebed.fluid.interface import DecomposedFluid, FluidDiscretisation

COUPLING_LAG_LIMIT = 0.25
"""How many of the shortest drag relaxation times τ = (m + m_a)/c_i of a mobile grain the coupling
interval h = ``fluid_every`` × Δt may span. The fluid steps with the grains' velocities of the last
exchange and the grains with the fluid's, each drag implicit in its own side. For one grain and
the fluid around it (relaxation times τ and τ_f = M_f/c, M_f the fluid's mass per grain), the slip
u − v is then multiplied over an interval by A = e^(−h/τ) − (h/τ_f)/(1 + h/τ_f), where the exact
factor is e^(−h(1/τ + 1/τ_f)). A is always within (−1, 1), so the lag is stable. In a packed bed
(τ_f = ρ_f ε/(ρ_s (1 − ε)) τ ≈ 0.25–0.27 τ for quartz or glass at ε = 0.4) A stays within 0.013 of
the exact factor, 1.3 % of the slip an interval starts with, up to h = τ/4; beyond, the error grows
(0.03 at 0.3 τ, 0.08 at 0.4 τ), and near 0.45 τ the slip flips sign at every exchange. The presets
keep h at most 0.03 τ at their own grain sizes (the tunnel's 2 mm sand under its waves, whose τ falls
to 0.012 s; Frey's beads 0.01 τ), and about 0.18 τ with the tunnels' sand made 0.1 mm."""


def coupling_lag_remedy(tau: float, dt: float) -> str:
    """What to change so that the coupling interval spans at most ``COUPLING_LAG_LIMIT`` of a drag
    relaxation time ``tau`` [s] at a grain step ``dt`` [s]."""
    most = int(COUPLING_LAG_LIMIT * tau / dt)
    if most >= 1:
        return f"lower coupling.fluid_every to at most {most} at this time.dt"
    return f"lower time.dt to at most {COUPLING_LAG_LIMIT * tau:.3g} s (coupling.fluid_every = 1 spans too much already)"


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
        model, again at every redistribution, and sums its deposits over the ranks."""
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
        self._check_coupling_lag(dt, time, iteration)

    def shortest_drag_relaxation(self) -> tuple[float, int, float]:
        """(τ, grain, z): the shortest drag relaxation time τ = (m + m_a)/c_i [s] among the mobile
        grains at the last exchange (c_i the drag coefficient, m_a the added mass), the grain's
        global id and its height [m]; (inf, −1, nan) when no grain feels a drag. On every rank of
        a decomposed run."""
        local = self.granular.local if self._decomposed else self.granular
        owned = local.owned
        rate = local.inverse_mass.numpy()[:owned] * local.drag_coefficient.numpy()[:owned]  # 1/τ; 0 for a fixed grain
        fastest = (0.0, -1, float("nan"))
        if owned and rate.max() > 0.0:
            k = int(rate.argmax())
            fastest = (float(rate[k]), int(local.global_ids[k]), float(local.x.numpy()[k, 2]))
        if self._decomposed:
            fastest = max(self.granular.comm.allgather(fastest), key=lambda found: (found[0], -found[1]))
        rate, grain, height = fastest
        return (1.0 / rate if rate > 0.0 else float("inf")), grain, height

    def _check_coupling_lag(self, dt: float, time: float, iteration: int) -> None:
        """Stop when the coupling interval spans more than ``COUPLING_LAG_LIMIT`` of the drag
        relaxation time of some grain (a case whose grains were made finer, say, with the same
        fluid_every)."""
        interval = self.fluid_every * dt
        tau, grain, height = self.shortest_drag_relaxation()
        if interval > COUPLING_LAG_LIMIT * tau:
            raise InstabilityError(
                f"t = {time:.6g} s (step {iteration}): the coupling interval coupling.fluid_every x time.dt = {interval:.3g} s "
                f"exceeds {COUPLING_LAG_LIMIT:g} of the drag relaxation time (m + m_a)/c = {tau:.3g} s of grain {grain} at "
                f"z = {height:.4g} m, beyond which the fluid lags the grains it drags (docs/model.md, \"The fluid's coupling "
                f"interval\"): {coupling_lag_remedy(tau, dt)}",
                time=time, iteration=iteration, quantity="coupling interval", index=grain,
            )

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
