"""The water column: a horizontally averaged fluid (1DV) from the floor, through the bed, to a top
above the wave boundary layer, driven by a forcing and closed by a turbulence closure.

``ColumnModel`` holds the column's state and advances it (``step``/``advance``); coupled to grains
it has the interface :class:`wavebed.fluid.in_bed.CoupledModel` uses (``attach``,
``update_porosity``, ``advance``, ``exchange``). Alone (no grains) it is a boundary-layer model
over a smooth or rough floor, verified against Stokes' second problem, Couette and Poiseuille
flow, the log law and a rough turbulent oscillatory boundary layer (``tests/verification/test_column.py``).
The equations are in :mod:`wavebed.fluid.column_kernels` and ``docs/model.md``.

Because the average runs over the whole horizontal plane, the cells may be finer than a grain;
plane (x–z) grains fill a slab one grain thick, 3D grains the box. All time-step limits are
absent: the diffusion and the drag are implicit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from wavebed.devices import record_launch, resolve_device
from wavebed.errors import InstabilityError
from wavebed.fluid import column_kernels as kernels
from wavebed.fluid import slabs
from wavebed.fluid.exact_sums import ExactSum
from wavebed.fluid.exchange import exchange_kernel, exchanged
from wavebed.fluid.recorded import RecordedFluid
from wavebed.physics import closures as closure_laws
from wavebed.physics import walls
from wavebed.physics.fluctuations import fluctuation_models
from wavebed.physics.forcing import Forcing

vec3 = wp.vec3d


def stretched_faces(top: float, cell_size: float, *, uniform_height: float = 0.0, stretching: float = 1.0, first_cell: float | None = None) -> np.ndarray:
    """Face heights from 0 to ``top`` [m]. Cells of ``cell_size`` up to ``uniform_height``, each
    above it ``stretching`` times the one below; or, with ``first_cell``, cells that grow by
    ``stretching`` from that size at the floor up to ``cell_size`` and stay there. The last cell
    ends exactly at ``top``."""
    if not (top > 0 and cell_size > 0 and stretching >= 1.0 and (first_cell is None or first_cell > 0)):
        raise ValueError("column faces need top > 0, cell_size > 0, first_cell > 0 and stretching >= 1")
    faces = [0.0]
    size = cell_size if first_cell is None else first_cell
    while faces[-1] < top * (1.0 - 1e-12):
        faces.append(faces[-1] + size)
        if first_cell is not None:
            size = min(size * stretching, max(cell_size, first_cell))
        elif faces[-1] >= uniform_height * (1.0 - 1e-12):
            size *= stretching
        if len(faces) > 100_000:
            raise ValueError("column faces: more than 100000 cells")
    faces = np.array(faces)
    if len(faces) > 2 and (faces[-1] - top) > 0.5 * (faces[-1] - faces[-2]):
        faces = faces[:-1]
    faces[-1] = top
    return faces


@dataclass(frozen=True, kw_only=True)
class ColumnLaws:
    """What the water column and each column of the extended grid share: the fluid, the closure,
    the drag, and how the grains see the bed."""

    density: float = 1000.0
    kinematic_viscosity: float = 1.0e-6
    closure: str = "mixing_length"
    kappa: float = closure_laws.KAPPA
    floor_roughness: float = 0.0  # Nikuradse k_s of the floor [m]; 0: smooth
    max_solid_fraction: float = 0.0  # Li & Sawamoto's φ_max; 0: the column's largest φ
    drag: str = "oda1995"
    min_porosity: float = 0.05
    inflow_velocity: float = 0.0  # superficial upward velocity through the floor [m/s]
    implicitness: float = 1.0  # θ of the diffusion: 1 backward Euler (robust with ν_t lagged), ½ Crank–Nicolson
    smoothing: float = 2.5e-3  # H: a grain sees the bed's porosity over a biweight kernel of this half-width [m] (1.25 d of 2 mm grains)
    bed_solid_fraction: float = 0.3  # φ_c: a cell counts fully as bed from this solid fraction up
    spread_radius: float | None = None  # R̄ of the drag's spreading sphere [m]; None: the grains' mean radius


@dataclass(frozen=True, kw_only=True)
class ColumnSettings(ColumnLaws):
    faces: tuple[float, ...]  # z of the faces [m], 0 first
    area: float  # horizontal area the grains are averaged over [m²]
    length_x: float = 1.0  # the grains' box length [m] (output coordinates)
    top_stress: float = 0.0  # shear stress on the top face along x [Pa] (0: free slip; a constant stress gives Couette flow)
    channel_width: float = 0.0  # W of a narrow flume whose side walls drag on the water [m]; 0: none
    side_wall_friction: str = walls.DEFAULT  # the walls' friction law, a name of walls.side_wall_laws
    lift_coefficient: float = 0.0  # C_L of the shear lift on grains (Wiberg & Smith 1985: 0.2); 0: none
    added_mass_coefficient: float = 0.0  # C_A of the grains' added mass (a sphere: 0.5); 0: none
    velocity_fluctuations: str = "none"  # how grains see turbulent fluctuations, a name of physics.fluctuations.fluctuation_models
    seed: int = 1  # of the fluctuations


def closure_parameters(laws: ColumnLaws) -> closure_laws.ClosureParameters:
    parameters = closure_laws.ClosureParameters()
    parameters.viscosity = laws.kinematic_viscosity
    parameters.density = laws.density
    parameters.kappa = laws.kappa
    parameters.floor_roughness = laws.floor_roughness
    parameters.max_solid_fraction = laws.max_solid_fraction
    return parameters


def column_constants(laws: ColumnLaws, area: float) -> kernels.ColumnConstants:
    """The kernels' constants of the shared laws (the column-only options at their off values)."""
    constants = kernels.ColumnConstants()
    constants.area = area
    constants.density = laws.density
    constants.viscosity = laws.kinematic_viscosity
    constants.min_porosity = laws.min_porosity
    constants.inflow = laws.inflow_velocity
    constants.implicitness = laws.implicitness
    constants.smoothing = laws.smoothing
    constants.bed_solid_fraction = laws.bed_solid_fraction
    constants.spread_radius = laws.spread_radius or 1.0e-3  # without grains it spreads nothing
    return constants


def forcing_table(forcing: Forcing, gravity: float, device) -> kernels.ForcingTable:
    """What the device reads of a forcing: dU∞/dt tabulated, and the steady accelerations."""
    table = kernels.ForcingTable()
    table.acceleration = wp.array(forcing.acceleration, dtype=wp.float64, device=device)
    table.step = forcing.table_step
    table.periodic = int(forcing.periodic)
    table.pressure_acceleration = forcing.pressure_acceleration
    table.slope_acceleration = gravity * forcing.bed_slope
    return table


def initial_turbulence(forcing: Forcing) -> tuple[float, float]:
    """(k, ω) that k–ω starts from: a weak turbulence, k = 1e-6 U₁², ω the forcing's frequency
    (1/s for a current)."""
    scale = max(forcing.velocity_amplitude, 0.01)
    return 1.0e-6 * scale * scale, 1.0 if not math.isfinite(forcing.period) else 2.0 * math.pi / forcing.period


class ColumnModel(RecordedFluid):
    """State of the water column on one device and the step that advances it."""

    STEP_LAUNCHES = ("spread", "step")

    DESCRIPTION = "water column: horizontal averages at the cell centres"
    FIELDS = {
        "u": ("m s-1", "interstitial fluid velocity, x component (horizontal average)"),
        "w": ("m s-1", "interstitial fluid velocity, z component (horizontal average)"),
        "p": ("Pa", "dynamic pressure of the vertical flow (p' = 0 at the top)"),
        "porosity": ("1", "porosity (fluid volume fraction), horizontal average"),
        "eddy_viscosity": ("m2 s-1", "turbulent eddy viscosity"),
    }
    FLOOR_FIELDS = {"floor_shear_stress": ("Pa", "fluid shear stress on the floor (z = 0, under any bed), x component")}

    def __init__(self, settings: ColumnSettings, forcing: Forcing, *, gravity: float = 9.81, device: str = "cpu"):
        faces = np.asarray(settings.faces, dtype=np.float64)
        if faces.ndim != 1 or faces.size < 3 or faces[0] != 0.0 or not np.all(np.diff(faces) > 0):
            raise ValueError("column faces must start at 0 and rise strictly, with at least 2 cells")
        self.settings = settings
        self.forcing = forcing
        self.device = d = resolve_device(device)
        n = faces.size - 1
        self.nz = n
        self.nx = 1
        self.height = float(faces[-1])
        self.faces = faces
        self.centres = 0.5 * (faces[1:] + faces[:-1])
        column = closure_laws.Column()
        column.nz = n
        column.z_face = wp.array(faces, dtype=wp.float64, device=d)
        column.z_centre = wp.array(self.centres, dtype=wp.float64, device=d)
        column.u = wp.full(n, float(forcing.free_stream_at(0.0)), dtype=wp.float64, device=d)
        column.eps = wp.ones(n, dtype=wp.float64, device=d)
        column.drag = wp.zeros(n, dtype=wp.float64, device=d)
        column.nu_t = wp.zeros(n + 1, dtype=wp.float64, device=d)
        k, omega = initial_turbulence(forcing)
        column.k = wp.full(n, k, dtype=wp.float64, device=d)
        column.omega = wp.full(n, omega, dtype=wp.float64, device=d)
        column.status = wp.zeros(2, dtype=wp.float64, device=d)
        for name in ("lower", "diagonal", "upper", "right"):
            setattr(column, name, wp.zeros(n, dtype=wp.float64, device=d))
        self.column = column
        self.parameters = closure_parameters(settings)
        constants = column_constants(settings, settings.area)
        constants.top_stress = settings.top_stress
        constants.channel_width = settings.channel_width
        constants.lift_coefficient = settings.lift_coefficient
        constants.added_mass_coefficient = settings.added_mass_coefficient
        constants.fluctuations = fluctuation_models[settings.velocity_fluctuations].code
        constants.seed = int(settings.seed)
        self.constants = constants
        self.table = forcing_table(forcing, gravity, d)
        # the deposit's sums, on the one column of the grid's deposit (slabs.deposit_solid)
        self.solid = wp.zeros((1, n), dtype=wp.float64, device=d)  # the mobile grains' volume per cell, being deposited
        self.solid_momentum = wp.zeros((1, n), dtype=vec3, device=d)  # and their volume × velocity
        self.fixed_solid = wp.zeros((1, n), dtype=wp.float64, device=d)  # the fixed grains' volume, deposited once
        self.shape = slabs.GridShape()
        self.shape.nx, self.shape.ny, self.shape.nz = 1, 1, n
        self.rise_velocity = wp.zeros(n, dtype=wp.float64, device=d)  # the solid's mean vertical velocity w̄_p
        self.source = wp.zeros(n, dtype=wp.float64, device=d)  # S_x of the implicit drag
        self.vertical_force_last = wp.zeros(n, dtype=wp.float64, device=d)  # f_z of the last exchange
        # the exchange's deposits on the nodes (cell centres): c, c u_p,x and the vertical drag
        self.node_drag = wp.zeros(n, dtype=wp.float64, device=d)
        self.node_source = wp.zeros(n, dtype=wp.float64, device=d)
        self.node_vertical = wp.zeros(n, dtype=wp.float64, device=d)
        # the grains' deposits are summed exactly, in any order (fluid/exact_sums.py)
        self._solid_sums, self._momentum_sums = ExactSum(self.solid), ExactSum(self.solid_momentum)
        self._node_sums = [ExactSum(array) for array in (self.node_drag, self.node_source, self.node_vertical)]
        # what a grain sees of the bed around each centre (kernels.smooth_bed)
        self.seen_eps = wp.ones(n, dtype=wp.float64, device=d)
        self.seen_flux = wp.zeros(n, dtype=wp.float64, device=d)
        self.seen_force = wp.zeros(n, dtype=wp.float64, device=d)
        self.seen_u = wp.zeros(n, dtype=wp.float64, device=d)
        self.fluid_acceleration = wp.zeros(n, dtype=wp.float64, device=d)  # ∂u/∂t of the last step
        self.seen_shear = wp.zeros(n, dtype=wp.vec2d, device=d)  # (|∂u/∂z|, ν_t |∂u/∂z|) per centre, for the fluctuations
        self.bed_top = wp.zeros(1, dtype=wp.int32, device=d)  # the highest cell holding grains
        self.exchange_count = wp.zeros(1, dtype=wp.int32, device=d)  # steps taken: the fluctuations' random stream
        self.stencils = tabulate_stencils(self.column.z_face, self.column.z_centre, constants)
        self._make_clock(d)
        self._step = step_kernel(settings.closure, settings.side_wall_friction)
        self._exchange = exchange_kernel(settings.drag, kernels.column_sampling)
        self._grains = None

    # --- the state the output and the tests read ------------------------------------------------

    def velocity(self) -> np.ndarray:
        """u at the cell centres [m/s]."""
        return self.column.u.numpy().copy()

    def eddy_viscosity(self) -> np.ndarray:
        """ν_t on the faces [m²/s]."""
        return self.column.nu_t.numpy().copy()

    def floor_shear_stress(self) -> float:
        """τ_0 [Pa] of the last step: the fluid's stress on the floor along x."""
        return float(self.column.status.numpy()[0])

    # --- stepping -------------------------------------------------------------------------------

    def _record(self, dt: float) -> None:
        self._launches["step"] = record_launch(
            self._step, dim=1,
            inputs=[self.column, self.parameters, self.constants, self.table, self.clock, dt, self.source],
            outputs=[self.node_drag, self.node_source, self.node_vertical, self.fluid_acceleration, self.exchange_count],
            device=self.device,
        )
        self._launches["spread"] = record_launch(
            kernels.spread_drag, dim=self.nz,
            inputs=[self.column.z_face, self.constants, self.stencils, self.node_drag, self.node_source, self.node_vertical],
            outputs=[self.column.drag, self.source, self.vertical_force_last], device=self.device,
        )

    def run(self, dt: float, steps: int, start_time: float = 0.0, *, every: int = 0, callback=None) -> float:
        """``steps`` steps of dt from ``start_time`` (a column without grains); ``callback(time)``
        every ``every`` steps. Returns the end time."""
        time = start_time
        for n in range(1, steps + 1):
            time = start_time + n * dt
            self.step(dt, time)
            if every and callback is not None and n % every == 0:
                callback(time)
        return time

    # --- coupling to grains ---------------------------------------------------------------------

    def attach(self, granular) -> None:
        """Record the porosity deposit and the exchange on a GranularModel's arrays."""
        g, d = granular, self.device
        self._grains = g
        # the grains this model steps (a rank's owned ones; its ghosts are deposited by their owners)
        # (Warp cannot slice an empty array: clear water has none)
        x, v, radius, fixed = (array if g.owned == array.shape[0] else array[: g.owned] for array in (g.x, g.v, g.radius, g.fixed))
        threads = -(-g.owned // g.per_thread)
        # the fixed grains never move: their volume is deposited once
        fixed_sums, unused = ExactSum(self.fixed_solid), ExactSum(wp.zeros_like(self.solid_momentum))
        wp.launch(
            slabs.deposit_solid, dim=threads,
            inputs=[x, v, radius, fixed, self.column.z_face, self.shape, slabs.DEPOSIT_FIXED, slabs.MOMENTUM_VERTICAL, g.per_thread],
            outputs=[fixed_sums.sums, unused.sums], device=d,
        )
        self._total(fixed_sums)
        self._launches["deposit"] = record_launch(
            slabs.deposit_solid, dim=threads,
            inputs=[x, v, radius, fixed, self.column.z_face, self.shape, slabs.DEPOSIT_MOBILE, slabs.MOMENTUM_VERTICAL, g.per_thread],
            outputs=[self._solid_sums.sums, self._momentum_sums.sums], device=d,
        )
        self._launches["finish"] = record_launch(
            kernels.finish_porosity, dim=self.nz,
            inputs=[self.solid, self.solid_momentum, self.fixed_solid, self.column.z_face, self.constants],
            outputs=[self.column.eps, self.rise_velocity], device=d,
        )
        self._launches["top"] = record_launch(
            kernels.highest_grain_cell, dim=1, inputs=[self.column.eps], outputs=[self.bed_top], device=d,
        )
        # each grain's velocity fluctuation and when it is renewed; the lift on it
        self.fluctuation = wp.zeros(g.count, dtype=vec3, device=d)
        self.renewal = wp.zeros(g.count, dtype=wp.float64, device=d)
        self.lift = wp.zeros(g.count, dtype=wp.float64, device=d)
        spread_over_grains(self, g, self.column.z_face, self.column.z_centre)
        if self.settings.added_mass_coefficient > 0.0:
            volume = 4.0 / 3.0 * np.pi * g.radius.numpy() ** 3
            g.set_added_mass(self.settings.added_mass_coefficient * self.settings.density * volume)
        self._launches["smooth"] = record_launch(
            kernels.smooth_bed, dim=self.nz,
            inputs=[self.column.z_face, self.column.z_centre, self.column.eps, self.column.u, self.rise_velocity,
                    self.vertical_force_last, self.column.nu_t, self.constants, self.stencils, self.bed_top],
            outputs=[self.seen_eps, self.seen_flux, self.seen_force, self.seen_u, self.seen_shear], device=d,
        )
        view = kernels.ColumnView()
        view.z_face, view.z_centre, view.constants, view.forcing, view.clock = (
            self.column.z_face, self.column.z_centre, self.constants, self.table, self.clock)
        view.seen_eps, view.seen_flux, view.seen_force, view.seen_u, view.seen_shear = (
            self.seen_eps, self.seen_flux, self.seen_force, self.seen_u, self.seen_shear)
        view.u, view.fluid_acceleration, view.exchange_count = self.column.u, self.fluid_acceleration, self.exchange_count
        view.fluctuation, view.renewal, view.lift_force = self.fluctuation, self.renewal, self.lift
        view.global_id = g.gid
        view.node_drag, view.node_source, view.node_vertical = (sums.sums for sums in self._node_sums)
        s = self.settings
        self._launches["exchange"] = record_launch(
            self._exchange, dim=threads,
            inputs=[x, v, radius, view, s.density, s.density * s.kinematic_viscosity, exchanged(g), g.per_thread],
            device=d,
        )

    def grain_arrays(self) -> dict[str, wp.array]:
        """The column's state of each attached grain, which moves with a grain to another rank
        (none before grains are attached)."""
        if self._grains is None:
            return {}
        return {"fluctuation": self.fluctuation, "renewal": self.renewal, "lift": self.lift}

    def update_porosity(self, *, keep_old: bool = True) -> None:
        """ε and w̄_p from the attached grains (the column needs no previous ε)."""
        self._launches["deposit"].launch()
        self._total(self._solid_sums, self._momentum_sums)
        self._launches["finish"].launch()
        self._launches["top"].launch()

    def exchange(self) -> None:
        """What the grains see of the bed, then the exchange with every grain."""
        self._launches["smooth"].launch()
        self._launches["exchange"].launch()
        self._total(*self._node_sums)

    def drag_on_fluid(self) -> np.ndarray:
        """Σ_k A Δz_k (S_k − K_k u_k, 0, f_z,k) [N]: the grains' drag (and lift) on the fluid as the last
        exchange left it on the nodes (before the next step spreads and clears it); with W the
        spreading, Σ_k A Δz_k K_k u_k = Σ_c N_c ū_c."""
        drag, source, u = self.node_drag.numpy(), self.node_source.numpy(), self.seen_u.numpy()
        return np.array([np.sum(source - drag * u), 0.0, np.sum(self.node_vertical.numpy())])

    def momentum_exchange(self, granular) -> tuple[np.ndarray, np.ndarray]:
        """(drag and lift of the fluid on all grains, the same of the grains on the fluid) [N] at the
        last exchange; every grain is in the column, so they cancel to round-off."""
        g = granular
        drag = g.drag_coefficient.numpy()[:, None] * (g.fluid_velocity.numpy() - g.v.numpy())
        on_grains = drag.sum(axis=0) + np.array([0.0, 0.0, self.lift.numpy().sum()])
        return on_grains, self.drag_on_fluid()

    # --- checks ---------------------------------------------------------------------------------

    def check_health(self, dt_fluid: float, time: float, iteration: int) -> None:
        """Stop on a value that is not finite, naming the quantity and the cell."""
        fields = [("u", self.column.u.numpy()), ("w", self.vertical_velocity()), ("eddy viscosity", self.column.nu_t.numpy()[:-1])]
        if closure_laws.closures[self.settings.closure].needs_k_omega:
            fields += [("k", self.column.k.numpy()), ("omega", self.column.omega.numpy())]
        for name, values in fields:
            bad = ~np.isfinite(values)
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise InstabilityError(
                    f"t = {time:.6g} s (step {iteration}): column {name} is not finite in cell {k} "
                    f"(z = {self.centres[k]:.4g} m)",
                    time=time, iteration=iteration, quantity=f"fluid {name}", index=k,
                )

    # --- state and output -----------------------------------------------------------------------

    def _state_arrays(self) -> dict[str, object]:
        """What the next fluid step needs and cannot remake: K, S and what the grains see are made
        again by the step and the exchange before they are read."""
        c = self.column
        state = {
            "u": c.u, "eps": c.eps, "nu_t": c.nu_t, "k": c.k, "omega": c.omega, "status": c.status,
            "rise_velocity": self.rise_velocity, "vertical_force_last": self.vertical_force_last,
            "node_drag": self.node_drag, "node_source": self.node_source, "node_vertical": self.node_vertical,
            "exchange_count": self.exchange_count,
        }
        if self._grains is not None:
            state.update(fluctuation=self.fluctuation, renewal=self.renewal)
        return state

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([0.5 * self.settings.length_x]), self.centres.copy()

    def cell_edges(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([0.0, self.settings.length_x]), self.faces.copy()

    def vertical_velocity(self) -> np.ndarray:
        """w [m/s] at the centres from the mixture's volume conservation, ε w + φ w̄_p = q."""
        eps = self.column.eps.numpy()
        return (self.settings.inflow_velocity - (1.0 - eps) * self.rise_velocity.numpy()) / eps

    def dynamic_pressure(self) -> np.ndarray:
        """p′ [Pa] at the centres from ε ∂p′/∂z = f_z (the grains' vertical drag), p′ = 0 at the top."""
        gradient = self.vertical_force_last.numpy() / self.column.eps.numpy()
        z = self.centres
        p = np.empty_like(gradient)
        p[-1] = -gradient[-1] * (self.faces[-1] - z[-1])
        p[:-1] = p[-1] - np.cumsum((0.5 * (gradient[:-1] + gradient[1:]) * np.diff(z))[::-1])[::-1]
        return p

    def fields(self) -> dict[str, np.ndarray]:
        """(nz, 1) fields at the centres, keyed as in FIELDS."""
        nu_t = self.column.nu_t.numpy()
        return {
            "u": self.column.u.numpy()[:, None].copy(),
            "w": self.vertical_velocity()[:, None],
            "p": self.dynamic_pressure()[:, None],
            "porosity": self.column.eps.numpy()[:, None].copy(),
            "eddy_viscosity": 0.5 * (nu_t[1:] + nu_t[:-1])[:, None],
        }

    def floor_fields(self) -> dict[str, np.ndarray]:
        """(1,) fields at the floor, keyed as in FLOOR_FIELDS: the clear-water run's bed shear."""
        return {"floor_shear_stress": np.array([self.floor_shear_stress()])}


def spread_over_grains(fluid, granular, z_face, z_centre) -> None:
    """Where the case sets no spreading radius, spread a fluid's drag (the water column's or the
    extended grid's) over spheres of the attached grains' run mean radius: the stencils are
    tabulated again only when that radius changes, since a rank's local model is attached again at
    every redistribution with the run's same one (0.9 ms each time, under the profiler)."""
    if granular.count and not fluid.settings.spread_radius and fluid.constants.spread_radius != granular.run_mean_radius:
        fluid.constants.spread_radius = granular.run_mean_radius
        fluid.stencils = tabulate_stencils(z_face, z_centre, fluid.constants)
        fluid._recorded_dt = None  # recorded launches carry a copy of the constants and stencils


def tabulate_stencils(z_face, z_centre, constants) -> kernels.Stencils:
    """The geometric weights (kernels.Stencils) of the faces z_face, centres z_centre, kernel
    half-width H and spreading radius R̄ of ``constants``, for the water column or the extended
    grid's columns; each table as wide as its longest row: the cells a centre's kernel and its
    sphere reach, and the nodes whose spheres reach a cell, counted here with the device loops'
    bounds."""
    faces, centres, device = z_face.numpy(), z_centre.numpy(), z_face.device
    nz = centres.size

    def longest(lowest_edges, highest_edges, tops) -> int:
        first = np.clip(np.searchsorted(faces, lowest_edges, side="right") - 1, 0, nz - 1)
        return max(int(np.max(np.searchsorted(highest_edges, tops, side="left") - first)), 1)

    width, radius = constants.smoothing, constants.spread_radius
    shapes = {
        "kernel_weight": longest(centres - width, faces[:nz], centres + width),
        "sphere_volume": longest(centres - radius, faces[:nz], centres + radius),
        "spread_share": longest(faces[:nz] - radius, centres, faces[1:] + radius),
    }
    stencils = kernels.Stencils()
    for prefix, table in [("kernel", "kernel_weight"), ("sphere", "sphere_volume"), ("spread", "spread_share")]:
        setattr(stencils, f"{prefix}_first", wp.zeros(nz, dtype=wp.int32, device=device))
        setattr(stencils, f"{prefix}_count", wp.zeros(nz, dtype=wp.int32, device=device))
        setattr(stencils, table, wp.zeros((nz, shapes[table]), dtype=wp.float64, device=device))
    stencils.sphere_inside = wp.zeros(nz, dtype=wp.float64, device=device)
    wp.launch(kernels.tabulate_stencils, dim=nz, inputs=[z_face, z_centre, constants, stencils], device=device)
    for prefix, table in [("kernel", "kernel_weight"), ("sphere", "sphere_volume"), ("spread", "spread_share")]:
        longest_row = int(getattr(stencils, f"{prefix}_count").numpy().max())
        if longest_row > shapes[table]:
            raise RuntimeError(f"column stencil {table}: a row of {longest_row} entries, tabulated for {shapes[table]}")
    return stencils


@functools.cache
def step_kernel(closure: str, side_wall_friction: str = walls.DEFAULT):
    return kernels.make_column_step(closure_laws.closures[closure].update, walls.side_wall_laws[side_wall_friction])
