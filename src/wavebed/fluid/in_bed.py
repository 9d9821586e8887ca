"""The fluid in the bed: volume-averaged flow on a staggered grid, and its coupling to the grains.

``FluidModel`` holds the fluid state and advances it (``step``); ``CoupledModel`` steps a
``GranularModel`` and a ``FluidModel`` together, exchanging drag and pressure forces, with the same
``step(dt, steps)`` interface as the grain model so a ``Simulation`` runs either.

Time step limits of the fluid step Δt_f = n Δt (the fluid steps every n grain steps): advection
CFL |u| Δt_f/Δx < 1 and diffusion ν Δt_f/Δx² < 1/4 (both explicit), enforced by ``check_health``.
The drag is implicit on the fluid side and the grains' response to the pressure is in the
pressure equation, so neither limits Δt_f; the grains themselves see the fluid frozen over the n
steps, which is accurate while n Δt is short against their drag relaxation time ρ_s(1−ε)/β.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from wavebed.devices import record_launch, resolve_device
from wavebed.errors import InstabilityError
from wavebed.fluid import in_bed_kernels as kernels
from wavebed.fluid import in_bed_pressure as pressure
from wavebed.fluid.exact_sums import ExactSum
from wavebed.fluid.exchange import exchange_kernel, exchanged
from wavebed.fluid.recorded import RecordedFluid
from wavebed.physics import waves
from wavebed.physics.drag import drag_laws
from wavebed.physics.porosity import porosity_schemes

vec3 = wp.vec3d
TOPS = {"waves": kernels.TOP_WAVES, "open": kernels.TOP_OPEN}
BOTTOMS = {"wall": kernels.BOTTOM_WALL, "inflow": kernels.BOTTOM_INFLOW}


@dataclass(frozen=True)
class LinearWave:
    """Linear wave of height H and period T over still-water depth h, whose bed (z′ = −h) is at
    z = bed_level of the model."""

    height: float
    period: float
    depth: float
    bed_level: float
    gravity: float = 9.81
    density: float = 1000.0

    @property
    def wavenumber(self) -> float:
        return waves.wavenumber(self.depth, self.period, self.gravity)

    def struct(self) -> kernels.Wave:
        """The wave's constants for the kernels (its time is read from the fluid's clock)."""
        k = self.wavenumber
        wave = kernels.Wave()
        wave.k = k
        wave.omega = 2.0 * math.pi / self.period
        wave.velocity_amplitude = waves.near_bed_velocity_amplitude(self.height, self.depth, self.period, self.gravity)
        wave.pressure_amplitude = self.density * self.gravity * 0.5 * self.height / math.cosh(k * self.depth)
        wave.bed_level = self.bed_level
        return wave


@dataclass(frozen=True)
class FluidSettings:
    length_x: float
    computed_height: float
    cell_size: float  # Δz, and Δx unless cell_size_x is given (Δx is adjusted to divide length_x)
    density: float = 1000.0
    kinematic_viscosity: float = 1.0e-6
    grain_density: float = 2650.0
    top: str = "waves"
    bottom: str = "wall"
    inflow_velocity: float = 0.0
    sides: str = "open"
    porosity: str = "area"
    smoothing_width: float = 0.0
    drag: str = "oda1995"
    slab_thickness: float = 2.0e-3
    min_porosity: float = 0.05
    pressure_solver: str = "direct"  # a PRESSURE_SOLVERS name
    pressure_tolerance: float = 1.0e-4
    max_pressure_iterations: int = 20000
    relaxation: float = 1.7
    cell_size_x: float | None = None


def pressure_ordering(nx: int, nz: int, periodic: bool) -> tuple[np.ndarray, int]:
    """(row of the pressure matrix for each cell i + nx k, bandwidth): the cells numbered along
    the grid's shorter side, so that every coupling lies within the band. Column by column, k
    fastest, the bandwidth is nz, or 2 nz when periodic: the columns are then taken in the order
    0, nx−1, 1, nx−2, …, which puts column 0 beside its periodic neighbour nx−1 and every other
    pair of neighbours two places apart. Row by row, i fastest, it is nx, periodic or not."""
    i, k = np.meshgrid(np.arange(nx), np.arange(nz))  # (nz, nx): flat index i + nx k
    by_columns = 2 * nz if periodic and nx >= 3 else nz
    if by_columns <= nx:
        if periodic and nx >= 3:
            order = np.where(i <= (nx - 1) // 2, 2 * i, 2 * (nx - 1 - i) + 1)
        else:
            order = i
        return (order * nz + k).ravel().astype(np.int32), by_columns
    return (i + nx * k).ravel().astype(np.int32), nx


class DirectPressure:
    """``pressure.solve_pressure_direct`` on a band numbered by ``pressure_ordering``: its scratch
    and launch arguments, and when its residual stops the run."""

    kernel = pressure.solve_pressure_direct

    def __init__(self, settings: FluidSettings, nx: int, nz: int, periodic: bool, device):
        self.settings = settings
        position, bandwidth = pressure_ordering(nx, nz, periodic)
        self.arguments = [
            wp.array(position, dtype=wp.int32, device=device),
            wp.array(np.argsort(position).astype(np.int32), dtype=wp.int32, device=device),
            wp.zeros((nx * nz, bandwidth + 1), dtype=wp.float64, device=device),
            wp.zeros(nx * nz, dtype=wp.float64, device=device),
        ]

    def failure(self, sweeps: float, change: float) -> str | None:
        tolerance = self.settings.pressure_tolerance
        if change > tolerance:
            return f"the direct pressure solve left a residual: one more sweep would change p' by {change:.3e} Pa > tolerance {tolerance:.1e} Pa"
        return None


class SorPressure:
    """``pressure.solve_pressure`` (SOR): its launch arguments, and when it has not converged."""

    kernel = pressure.solve_pressure

    def __init__(self, settings: FluidSettings, nx: int, nz: int, periodic: bool, device):
        self.settings = settings
        self.arguments = [settings.pressure_tolerance, settings.max_pressure_iterations, settings.relaxation]

    def failure(self, sweeps: float, change: float) -> str | None:
        s = self.settings
        if sweeps >= s.max_pressure_iterations and change > s.pressure_tolerance:
            return (f"the pressure solve did not converge in {int(sweeps)} sweeps "
                    f"(last change {change:.3e} Pa > tolerance {s.pressure_tolerance:.1e} Pa)")
        return None


PRESSURE_SOLVERS = {"direct": DirectPressure, "sor": SorPressure}


class FluidModel(RecordedFluid):
    """Fluid state on the staggered grid of the computed (in-bed) region, one device."""

    STEP_LAUNCHES = ("top", "predict", "pressure", "project")

    DESCRIPTION = "computed in-bed region, cell centres"
    FIELDS = {
        "u": ("m s-1", "interstitial fluid velocity, x component"),
        "w": ("m s-1", "interstitial fluid velocity, z component"),
        "p": ("Pa", "dynamic pressure p' (less hydrostatic)"),
        "porosity": ("1", "porosity (fluid volume fraction)"),
    }
    FLOOR_FIELDS: dict[str, tuple[str, str]] = {}  # its bottom is in the bed, not a floor the flow shears

    def __init__(self, settings: FluidSettings, wave: LinearWave | None, device: str = "cpu"):
        if settings.top not in TOPS or settings.bottom not in BOTTOMS or settings.sides not in ("open", "periodic"):
            raise ValueError(f"fluid boundaries: top in {list(TOPS)}, bottom in {list(BOTTOMS)}, sides in ['open', 'periodic']")
        if settings.top == "waves" and wave is None:
            raise ValueError("a wave is needed for the wave-theory top boundary")
        if settings.pressure_solver not in PRESSURE_SOLVERS:
            raise ValueError(f"pressure solver {settings.pressure_solver!r}: allowed {list(PRESSURE_SOLVERS)}")
        self.settings = settings
        self.wave = wave
        self.device = resolve_device(device)
        self.scheme = porosity_schemes[settings.porosity]
        drag_laws[settings.drag]  # unknown names fail here, listing the known ones
        nx = max(1, int(round(settings.length_x / (settings.cell_size_x or settings.cell_size))))
        nz = max(1, int(math.ceil(settings.computed_height / settings.cell_size - 1e-9)))
        self.nx, self.nz = nx, nz
        grid = kernels.Grid()
        grid.nx, grid.nz = nx, nz
        grid.dx, grid.dz = settings.length_x / nx, settings.cell_size
        grid.periodic = int(settings.sides == "periodic")
        grid.top, grid.bottom = TOPS[settings.top], BOTTOMS[settings.bottom]
        grid.inflow = settings.inflow_velocity
        grid.slab = settings.slab_thickness * self.scheme.slab_factor
        grid.density = settings.density
        grid.viscosity = settings.kinematic_viscosity
        grid.grain_density = settings.grain_density
        grid.min_porosity = settings.min_porosity
        self.grid = grid
        self.height = nz * grid.dz
        self.cell_measure = self.scheme.cell_measure(grid.dx, grid.dz, settings.slab_thickness)
        d = self.device
        cells, u_faces, w_faces = nx * nz, (nx + 1) * nz, nx * (nz + 1)
        self.u = wp.zeros(u_faces, dtype=wp.float64, device=d)
        self.w = wp.zeros(w_faces, dtype=wp.float64, device=d)
        self.u_star = wp.zeros(u_faces, dtype=wp.float64, device=d)
        self.w_star = wp.zeros(w_faces, dtype=wp.float64, device=d)
        self.p = wp.zeros(cells, dtype=wp.float64, device=d)
        self.rhs = wp.zeros(cells, dtype=wp.float64, device=d)
        self.inverse_diagonal = wp.zeros(cells, dtype=wp.float64, device=d)
        self.pressure_weights = wp.zeros(cells, dtype=wp.vec4d, device=d)  # west, east, south, north
        self.eps = wp.ones(cells, dtype=wp.float64, device=d)
        self.eps_old = wp.ones(cells, dtype=wp.float64, device=d)
        self.grain_velocity = wp.zeros(cells, dtype=vec3, device=d)
        self.solid = wp.zeros(cells, dtype=wp.float64, device=d)
        self.fixed_solid = wp.zeros(cells, dtype=wp.float64, device=d)  # the fixed grains' measure, deposited once
        self.mobile_solid = wp.zeros(cells, dtype=wp.float64, device=d)
        self.mobile_fraction = wp.zeros(cells, dtype=wp.float64, device=d)
        self.solid_momentum = wp.zeros(cells, dtype=vec3, device=d)
        # implicit drag of the grains on the fluid: −K u + S per unit volume, on each face
        self.drag_u = wp.zeros(u_faces, dtype=wp.float64, device=d)
        self.source_u = wp.zeros(u_faces, dtype=wp.float64, device=d)
        self.drag_w = wp.zeros(w_faces, dtype=wp.float64, device=d)
        self.source_w = wp.zeros(w_faces, dtype=wp.float64, device=d)
        self.status = wp.zeros(3, dtype=wp.float64, device=d)
        # the grains' deposits are summed exactly, in any order (fluid/exact_sums.py)
        self._solid_sums = [ExactSum(array) for array in (self.solid, self.mobile_solid, self.solid_momentum)]
        self._face_sums = [ExactSum(array) for array in (self.drag_u, self.source_u, self.drag_w, self.source_w)]
        self.pressure_solver = PRESSURE_SOLVERS[settings.pressure_solver](settings, nx, nz, grid.periodic != 0, d)
        self.mobility_u = wp.zeros(u_faces, dtype=wp.float64, device=d)
        self.mobility_w = wp.zeros(w_faces, dtype=wp.float64, device=d)
        self.coefficient_u = wp.zeros(u_faces, dtype=wp.float64, device=d)
        self.coefficient_w = wp.zeros(w_faces, dtype=wp.float64, device=d)
        self.gradient_u = wp.zeros(u_faces, dtype=wp.float64, device=d)  # ∂p'/∂x on x-faces
        self.gradient_w = wp.zeros(w_faces, dtype=wp.float64, device=d)  # ∂p'/∂z on z-faces
        # the time the wave is at, read by every kernel so that recorded launches follow it
        self._make_clock(d)
        # the wave's constants; its time comes from the clock
        self.wave_shape = wave.struct() if wave is not None else kernels.Wave()
        self.top_row = kernels.TopRow()
        self.top_row.u = wp.zeros(nx + 3, dtype=wp.float64, device=d)
        self.top_row.w = wp.zeros(nx + 2, dtype=wp.float64, device=d)
        self.top_row.p = wp.zeros(nx, dtype=wp.float64, device=d)
        self._porosity_kernel = _porosity_kernel(settings.porosity)
        self._grains = None

    def attach(self, granular) -> None:
        """Record the porosity deposit and the exchange on a GranularModel's arrays."""
        g = granular
        # the grains this model steps (a rank's owned ones; its ghosts are deposited by their owners)
        self._grains = tuple(array if g.owned == array.shape[0] else array[: g.owned] for array in (g.x, g.v, g.radius, g.fixed))
        self._per_thread = g.per_thread
        self._reach = self.scheme.reach(g.run_largest_radius, self.settings.smoothing_width)
        self._record_porosity()
        view = kernels.InBedView()
        view.u, view.w, view.gradient_u, view.gradient_w, view.eps = self.u, self.w, self.gradient_u, self.gradient_w, self.eps
        view.grid, view.wave_shape, view.clock = self.grid, self.wave_shape, self.clock
        view.drag_u, view.source_u, view.drag_w, view.source_w = (sums.sums for sums in self._face_sums)
        s = self.settings
        x, v, radius, _ = self._grains
        self._launches["exchange"] = record_launch(
            exchange_kernel(s.drag, kernels.in_bed_sampling), dim=-(-g.owned // g.per_thread),
            inputs=[x, v, radius, view, s.density, s.density * s.kinematic_viscosity, exchanged(g), g.per_thread],
            device=self.device,
        )

    def exchange(self) -> None:
        """Sample the fluid at every grain (at the clock's time) and deposit the grains' drag."""
        self._launches["exchange"].launch()
        self._total(*self._face_sums)

    def _record_porosity(self) -> None:
        d, (x, v, radius, fixed) = self.device, self._grains
        grains = [x, v, radius, fixed, self._reach, self.settings.smoothing_width, self.settings.length_x, self.grid]
        threads = -(-x.shape[0] // self._per_thread)
        # fixed grains add nothing to the mobile sums (they are at rest)
        fixed = ExactSum(self.fixed_solid)
        unused = [ExactSum(wp.zeros_like(array)) for array in (self.mobile_solid, self.solid_momentum)]
        wp.launch(self._porosity_kernel, dim=threads, inputs=grains + [kernels.DEPOSIT_FIXED],
                  outputs=[fixed.sums, *(sums.sums for sums in unused), self._per_thread], device=d)
        self._total(fixed)
        self._launches["deposit"] = record_launch(
            self._porosity_kernel, dim=threads, inputs=grains + [kernels.DEPOSIT_MOBILE],
            outputs=[*(sums.sums for sums in self._solid_sums), self._per_thread], device=d,
        )
        self._launches["finish"] = record_launch(
            kernels.finish_porosity, dim=self.nx * self.nz,
            inputs=[self.solid, self.mobile_solid, self.solid_momentum, self.fixed_solid, self.cell_measure, self.grid, 1],
            outputs=[self.eps_old, self.eps, self.mobile_fraction, self.grain_velocity], device=d,
        )

    def update_porosity(self, *, keep_old: bool = True) -> None:
        """ε and ū_p from the attached grains; the previous ε is kept for ∂ε/∂t."""
        self._launches["deposit"].launch()
        self._total(*self._solid_sums)
        finish = self._launches["finish"]
        if not keep_old:
            finish.set_param_by_name("keep_old", 0)
        finish.launch()
        if not keep_old:
            finish.set_param_by_name("keep_old", 1)

    def _record(self, dt: float) -> None:
        d, grid = self.device, self.grid
        faces = (self.nx + 1) * self.nz + self.nx * (self.nz + 1)
        self._launches["top"] = record_launch(
            kernels.wave_top_row, dim=self.nx + 3, inputs=[grid, self.wave_shape, self.clock, self.top_row], device=d,
        )
        self._launches["predict"] = record_launch(
            kernels.predict, dim=faces,
            inputs=[self.u, self.w, self.eps_old, self.eps, self.mobile_fraction, self.drag_u, self.source_u,
                    self.drag_w, self.source_w, grid, self.top_row, dt],
            outputs=[self.u_star, self.w_star, self.mobility_u, self.mobility_w, self.coefficient_u, self.coefficient_w],
            device=d,
        )
        system = pressure.PressureSystem()
        for name in ("u_star", "w_star", "eps", "grain_velocity", "coefficient_u", "coefficient_w", "rhs", "inverse_diagonal"):
            setattr(system, name, getattr(self, name))
        system.weights, system.grid, system.top = self.pressure_weights, grid, self.top_row
        solver = self.pressure_solver
        self._launches["pressure"] = record_launch(
            solver.kernel, dim=1, inputs=[system, *solver.arguments], outputs=[self.p, self.status], device=d,
        )
        self._launches["project"] = record_launch(
            pressure.project, dim=faces,
            inputs=[self.u_star, self.w_star, self.p, self.mobility_u, self.mobility_w, grid, self.top_row],
            outputs=[self.u, self.w, self.gradient_u, self.gradient_w], device=d,
        )

    def drag_on_fluid(self) -> np.ndarray:
        """Total drag force of the grains on the fluid [N]: Σ V_cell (S − K u) over the faces."""
        volume = self.grid.dx * self.grid.dz * self.grid.slab
        fx = np.sum(self.source_u.numpy() - self.drag_u.numpy() * self.u.numpy())
        fz = np.sum(self.source_w.numpy() - self.drag_w.numpy() * self.w.numpy())
        return volume * np.array([fx, 0.0, fz])

    def momentum_exchange(self, granular) -> tuple[np.ndarray, np.ndarray]:
        """(total drag of the fluid on the grains inside the computed region, total drag of the
        grains on the fluid) [N], both at the last exchange; they cancel to round-off. Grains
        above the region feel the imposed wave, whose reaction is not modelled."""
        g = granular
        inside = g.x.numpy()[:, 2] < self.height
        drag = g.drag_coefficient.numpy()[:, None] * (g.fluid_velocity.numpy() - g.v.numpy())
        return drag[inside].sum(axis=0), self.drag_on_fluid()

    # --- checks ---------------------------------------------------------------------------------

    def check_health(self, dt_fluid: float, time: float, iteration: int) -> None:
        """Stop on NaN, an unconverged pressure solve, or a broken CFL or diffusion limit."""
        sweeps, change, worst = self.status.numpy()
        u, w, p = self.u.numpy(), self.w.numpy(), self.p.numpy()
        g = self.grid
        for name, values, shape in (("u", u, (self.nz, self.nx + 1)), ("w", w, (self.nz + 1, self.nx)), ("p", p, (self.nz, self.nx))):
            bad = ~np.isfinite(values)
            if bad.any():
                k, i = np.unravel_index(int(np.flatnonzero(bad)[0]), shape)
                raise InstabilityError(
                    f"t = {time:.6g} s (step {iteration}): fluid {name} is not finite at cell column {i}, row {k}",
                    time=time, iteration=iteration, quantity=f"fluid {name}", index=int(i + self.nx * k),
                )
        failure = self.pressure_solver.failure(sweeps, change)
        if failure:
            i, k = int(worst) % self.nx, int(worst) // self.nx
            raise InstabilityError(
                f"t = {time:.6g} s (step {iteration}): {failure}, largest at cell column {i}, row {k}",
                time=time, iteration=iteration, quantity="pressure", index=int(worst),
            )
        speed = max(np.abs(u).max(), np.abs(w).max())
        limits = [
            ("advection CFL |u| dt/dx", speed * dt_fluid / min(g.dx, g.dz), 1.0),
            ("diffusion number nu dt/dx^2", g.viscosity * dt_fluid / min(g.dx, g.dz) ** 2, 0.25),
        ]
        for label, value, limit in limits:
            if value > limit:
                raise InstabilityError(
                    f"t = {time:.6g} s (step {iteration}): fluid {label} = {value:.3g} exceeds {limit}: "
                    "lower time.dt or coupling.fluid_every",
                    time=time, iteration=iteration, quantity=label, index=None,
                )

    # --- state and output -----------------------------------------------------------------------

    _STATE = (
        "u", "w", "p", "eps", "eps_old", "mobile_fraction", "grain_velocity", "drag_u", "source_u", "drag_w", "source_w",
        "gradient_u", "gradient_w",
    )

    def state_dict(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name).numpy().copy() for name in self._STATE}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        for name in self._STATE:
            target = getattr(self, name)
            wp.copy(target, wp.array(state[name], dtype=target.dtype, device=self.device))

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.arange(self.nx) + 0.5) * self.grid.dx, (np.arange(self.nz) + 0.5) * self.grid.dz

    def cell_edges(self) -> tuple[np.ndarray, np.ndarray]:
        return np.arange(self.nx + 1) * self.grid.dx, np.arange(self.nz + 1) * self.grid.dz

    def fields(self) -> dict[str, np.ndarray]:
        """Cell-centred (nz, nx) fields: u, w [m/s] (interstitial), p [Pa] (dynamic), porosity."""
        u = self.u.numpy().reshape(self.nz, self.nx + 1)
        w = self.w.numpy().reshape(self.nz + 1, self.nx)
        return {
            "u": 0.5 * (u[:, :-1] + u[:, 1:]),
            "w": 0.5 * (w[:-1, :] + w[1:, :]),
            "p": self.p.numpy().reshape(self.nz, self.nx).copy(),
            "porosity": self.eps.numpy().reshape(self.nz, self.nx).copy(),
        }

    def floor_fields(self) -> dict[str, np.ndarray]:
        return {}


@functools.cache
def _porosity_kernel(name: str):
    return kernels.make_porosity_kernel(porosity_schemes[name].measure)
