"""The extended grid: the volume-averaged fluid on a staggered x–y–z grid from the floor, through the
bed, to a top above the wave boundary layer, for flows that vary along the bed: a progressive
wave's phase, ripples, a 3D bed's patches.

``GridModel`` holds the grid's state and advances it (``step``/``advance``); coupled to grains it
has the interface :class:`wavebed.fluid.in_bed.CoupledModel` uses, like the water column
(:mod:`wavebed.fluid.column`), whose vertical discretisation, closures, forcings and view of the
bed it shares: each column of the grid is a water column, and a horizontally uniform state steps
exactly as the column does (tested). The equations are in :mod:`wavebed.fluid.grid_kernels`, the
pressure solver in :mod:`wavebed.fluid.grid_pressure`.

Plane (x–z) grains take one cell in y, of the slab's thickness; 3D grains fill nx × ny columns,
periodic in x and y. Time-step limits: the explicit advection and horizontal diffusion,
|u| Δt_f/Δx < 1 and ν_e Δt_f/Δx² < 1/4, checked by ``check_health``; the vertical diffusion
and the drag are implicit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from wavebed.devices import ConditionalLaunches, record_launch, resolve_device
from wavebed.errors import InstabilityError
from wavebed.fluid import grid_kernels as kernels
from wavebed.fluid import grid_pressure as pressure
from wavebed.fluid import slabs
from wavebed.fluid.exact_sums import ExactSum
from wavebed.fluid.exchange import exchange_kernel, exchanged
from wavebed.fluid.column import (ColumnLaws, closure_parameters, column_constants, forcing_table, initial_turbulence,
                                  spread_over_grains, tabulate_stencils)
from wavebed.fluid.recorded import RecordedFluid
from wavebed.physics import closures as closure_laws
from wavebed.physics.forcing import Forcing

vec3 = wp.vec3d


@dataclass(frozen=True, kw_only=True)
class GridSettings(ColumnLaws):
    faces: tuple[float, ...]  # z of the faces [m], 0 first
    length_x: float  # the box along x [m]
    length_y: float  # the box along y, or the slab's thickness for plane grains [m]
    nx: int
    ny: int = 1
    grain_density: float = 2650.0  # ρ_s of the grains, whose response to p' the pressure equation holds
    pressure_tolerance: float = 1.0e-8  # ‖r‖ ≤ tol ‖b‖ ends the pressure iteration
    max_pressure_iterations: int = 60


class GridModel(RecordedFluid):
    """State of the extended grid on one device and the step that advances it."""

    DESCRIPTION = "extended grid: cell centres, averaged over y"
    FIELDS = {
        "u": ("m s-1", "interstitial fluid velocity, x component (average over y)"),
        "w": ("m s-1", "interstitial fluid velocity, z component (average over y)"),
        "p": ("Pa", "dynamic pressure p' (p' = 0 at the top; average over y)"),
        "porosity": ("1", "porosity (fluid volume fraction), average over y"),
        "eddy_viscosity": ("m2 s-1", "turbulent eddy viscosity (average over y)"),
    }
    FLOOR_FIELDS = {"floor_shear_stress": ("Pa", "fluid shear stress on the floor (z = 0, under any bed), x component (average over y)")}

    def __init__(self, settings: GridSettings, forcing: Forcing, *, gravity: float = 9.81, device: str = "cpu"):
        faces = np.asarray(settings.faces, dtype=np.float64)
        if faces.ndim != 1 or faces.size < 3 or faces[0] != 0.0 or not np.all(np.diff(faces) > 0):
            raise ValueError("grid faces must start at 0 and rise strictly, with at least 2 cells")
        if settings.nx < 1 or settings.ny < 1:
            raise ValueError("the grid needs at least one cell along x and y")
        self.settings = settings
        self.forcing = forcing
        self.device = d = resolve_device(device)
        nx, ny, nz = settings.nx, settings.ny, faces.size - 1
        self.nx, self.ny, self.nz = nx, ny, nz
        columns = nx * ny
        self.columns = columns
        self.faces = faces
        self.centres = 0.5 * (faces[1:] + faces[:-1])
        self.height = float(faces[-1])
        shape = slabs.GridShape()
        shape.nx, shape.ny, shape.nz = nx, ny, nz
        shape.dx, shape.dy = settings.length_x / nx, settings.length_y / ny
        shape.delay = forcing.period / forcing.wavelength if math.isfinite(forcing.wavelength) else 0.0
        self.shape = shape
        self.z_face = wp.array(faces, dtype=wp.float64, device=d)
        self.z_centre = wp.array(self.centres, dtype=wp.float64, device=d)

        def cells(levels: int = nz, dtype=wp.float64, value: float | None = None):
            if value is None:
                return wp.zeros((columns, levels), dtype=dtype, device=d)
            return wp.full((columns, levels), value, dtype=dtype, device=d)

        k_start, omega_start = initial_turbulence(forcing)

        def component(velocity):
            f = kernels.Faces()
            f.u = velocity
            f.eps = cells(velocity.shape[1], value=1.0)
            f.drag = cells(velocity.shape[1])
            f.source = cells(velocity.shape[1])
            f.nu_t = cells(nz + 1)
            f.k = cells(value=k_start)
            f.omega = cells(value=omega_start)
            f.status = cells(2)
            f.mobility = cells(velocity.shape[1])
            return f

        # u starts at the free stream of each face's x (a progressive wave's phase included)
        x_face = (np.arange(columns) % nx) * shape.dx
        start = np.repeat(forcing.free_stream_at(-x_face * shape.delay)[:, None], nz, axis=1)
        self.x_faces = component(wp.array(start, dtype=wp.float64, device=d))
        self.y_faces = component(cells())
        self.z_faces = component(cells(nz + 1))
        work = kernels.Work()
        work.lower, work.diagonal, work.upper, work.right = (cells() for _ in range(4))
        self.work = work
        self.parameters = closure_parameters(settings)
        self.constants = column_constants(settings, shape.dx * shape.dy)
        self.stencils = tabulate_stencils(self.z_face, self.z_centre, self.constants)
        self.table = forcing_table(forcing, gravity, d)
        self.eps = cells(value=1.0)
        self.solid = cells()
        self.solid_momentum = cells(dtype=vec3)
        self.fixed_solid = cells()
        self.solid_flux = cells(dtype=vec3)
        self.mobile_fraction = cells()
        self.face_solid_flux = cells(nz + 1, dtype=vec3)
        self.drag = cells()  # K per cell, spread from the nodes
        self.source = cells(dtype=vec3)  # S per cell
        self.node_drag = cells()
        self.node_source = cells(dtype=vec3)
        self.p = cells()
        self.rhs = cells()
        self.transmissibility = cells(dtype=vec3)
        self.u_centre, self.v_centre, self.w_centre = cells(), cells(), cells()
        self.pressure_gradient = cells(dtype=vec3)
        self.vertical_gradient = cells()
        self.seen_gradient = cells()
        self.seen_eps = cells(value=1.0)
        self.seen_rise = cells()  # φ w̄_p of the bed view
        self.rise = cells()  # w̄_p of each cell
        self.seen_velocity = cells(dtype=vec3)
        self.zero_profile = wp.zeros(nz, dtype=wp.float64, device=d)
        # the conjugate-gradient work: residual, preconditioned residual, direction, A d, and the
        # preconditioner's factors
        self.residual, self.preconditioned, self.direction, self.operator_direction, self.sweep, self.pivot = (cells() for _ in range(6))
        # before the first solve the table reads as a solve already done
        table = np.zeros((settings.max_pressure_iterations + 1, 4))
        table[0, pressure.DONE] = 1.0
        self.solver_table = wp.array(table, dtype=wp.float64, device=d)
        # the coarse correction on the plane averages: R r, A_c⁻¹ R r, A_c's Thomas factors
        self.level_residual = wp.zeros(nz, dtype=wp.float64, device=d)
        self.correction = wp.zeros(nz, dtype=wp.float64, device=d)
        self.coarse = wp.zeros((nz, 3), dtype=wp.float64, device=d)
        self.rhs_norm = wp.zeros(1, dtype=wp.float64, device=d)
        self.pressure_pending = wp.zeros(1, dtype=wp.int32, device=d)  # 1 until the solve of a step converges
        operator = pressure.Operator()
        operator.z_face, operator.z_centre, operator.shape = self.z_face, self.z_centre, shape
        operator.z_faces, operator.transmissibility = self.z_faces, self.transmissibility
        operator.mobile_fraction = self.mobile_fraction
        self.operator = operator
        self._make_clock(d)
        self.STEP_LAUNCHES = (
            "spread", "explicit", "predict_u", "predict_v", "predict_w", "system", "clear", "factor", "start",
            *(f"{name}_start" for name in PRESSURE_ITERATION[1:]), *(f"iteration{n}" for n in range(settings.max_pressure_iterations)),
            "project", "centres",
        )
        # the launches attach() records live beside the step's: a shared name would replace one
        clash = set(self.STEP_LAUNCHES) & set(ATTACH_LAUNCHES)
        if clash:
            raise RuntimeError(f"grid launch names used twice: {sorted(clash)}")
        self._predict = predict_kernel(settings.closure)
        self._exchange = exchange_kernel(settings.drag, kernels.grid_sampling)
        self._grains = None
        # the grains' deposits are summed exactly, in any order (fluid/exact_sums.py)
        self._node_sums = [ExactSum(self.node_drag), ExactSum(self.node_source)]

    # --- stepping -------------------------------------------------------------------------------

    def _record(self, dt: float) -> None:
        d, s, shape = self.device, self.settings, self.shape
        rho, nu = s.density, s.kinematic_viscosity
        z = (self.z_face, self.z_centre)
        cells = (self.columns, self.nz)
        launches = self._launches

        def record(name, kernel, dim, inputs):
            launches[name] = record_launch(kernel, dim=dim, inputs=inputs, device=d)

        record("spread", kernels.spread, cells, [self.z_face, shape, self.stencils, self.node_drag, self.node_source, self.drag, self.source])
        record("explicit", kernels.explicit_terms, cells, [
            *z, shape, rho, nu, self.eps, self.seen_eps, self.seen_rise, self.drag, self.source, self.solid_flux, self.x_faces,
            self.y_faces, self.z_faces, self.face_solid_flux])
        horizontal = [*z, shape, self.parameters, self.constants, self.table, self.clock, dt, self.x_faces, self.y_faces, self.work]
        record("predict_u", self._predict, self.columns, [*horizontal, 0])
        record("predict_v", self._predict, self.columns, [*horizontal, 1])
        record("predict_w", kernels.predict_vertical, self.columns, [
            *z, shape, rho, nu, s.inflow_velocity, dt, self.x_faces, self.z_faces, self.work])
        record("system", pressure.pressure_system, cells, [
            *z, shape, rho, s.grain_density, s.inflow_velocity, dt, self.x_faces, self.y_faces, self.z_faces,
            self.face_solid_flux, self.mobile_fraction, self.transmissibility, self.rhs])
        self.operator.grain_mobility = dt / s.grain_density
        op, table, tol = self.operator, self.solver_table, s.pressure_tolerance
        record("clear", pressure.clear_table, table.shape[0], [table, self.rhs_norm, self.pressure_pending])
        record("factor", pressure.factor_coarse, 1, [op, self.coarse])
        record("start", pressure.start_residual, cells, [op, self.rhs, self.p, self.residual, self.rhs_norm])
        update = [self.direction, self.operator_direction, table, self.p, self.residual, self.preconditioned, self.sweep, self.pivot,
                  self.level_residual]
        for n, suffix, names in pressure_iterations(s.max_pressure_iterations):
            iteration = {
                "apply": (pressure.apply_to_direction, cells, [op, n, self.direction, table, self.operator_direction]),
                "update": (pressure.update_and_precondition, self.columns, [op, n, *update]),
                "coarse": (pressure.solve_coarse, 1, [op, n, self.coarse, table, self.level_residual, self.correction]),
                "finish": (pressure.finish_preconditioning, self.columns, [op, n, self.correction, table, self.residual, self.preconditioned]),
                "direction": (pressure.new_direction, cells, [n, tol, self.preconditioned, self.rhs_norm, table, self.direction,
                                                              self.pressure_pending]),
            }
            recorded = [record_launch(kernel, dim=dim, inputs=inputs, device=d) for kernel, dim, inputs in (iteration[name] for name in names)]
            if n < 0:
                launches.update({f"{name}{suffix}": launch for name, launch in zip(names, recorded)})
            else:
                # skipped on the device once the solve has converged
                launches[f"iteration{n}"] = ConditionalLaunches(self.pressure_pending, recorded)
        record("project", pressure.project, cells, [*z, shape, self.p, self.x_faces, self.y_faces, self.z_faces])
        record("centres", kernels.centre_fields, cells, [
            *z, shape, self.p, self.x_faces, self.y_faces, self.z_faces, self.u_centre, self.v_centre, self.w_centre,
            self.pressure_gradient, self.vertical_gradient])

    def run(self, dt: float, steps: int, start_time: float = 0.0) -> float:
        """``steps`` steps of dt from ``start_time`` (a grid without grains). Returns the end time."""
        time = start_time
        for n in range(1, steps + 1):
            time = start_time + n * dt
            self.step(dt, time)
        return time

    # --- coupling to grains ---------------------------------------------------------------------

    def attach(self, granular) -> None:
        """Record the porosity deposit and the exchange on a GranularModel's arrays."""
        g, d = granular, self.device
        self._grains = g
        # the grains this model steps (a rank's owned ones; its ghosts are deposited by their owners)
        x, v, radius, fixed_grains = (array if g.owned == array.shape[0] else array[: g.owned] for array in (g.x, g.v, g.radius, g.fixed))
        threads = -(-g.owned // g.per_thread)
        fixed, unused = ExactSum(self.fixed_solid), ExactSum(wp.zeros_like(self.solid_momentum))
        wp.launch(slabs.deposit_solid, dim=threads, inputs=[
            x, v, radius, fixed_grains, self.z_face, self.shape, slabs.DEPOSIT_FIXED, slabs.MOMENTUM_ALL, g.per_thread, fixed.sums, unused.sums], device=d)
        self._total(fixed)
        self._solid_sums, self._momentum_sums = ExactSum(self.solid), ExactSum(self.solid_momentum)
        spread_over_grains(self, g, self.z_face, self.z_centre)
        launches = self._launches
        launches["deposit"] = record_launch(slabs.deposit_solid, dim=threads, inputs=[
            x, v, radius, fixed_grains, self.z_face, self.shape, slabs.DEPOSIT_MOBILE, slabs.MOMENTUM_ALL, g.per_thread, self._solid_sums.sums,
            self._momentum_sums.sums], device=d)
        launches["finish"] = record_launch(kernels.finish_porosity, dim=(self.columns, self.nz), inputs=[
            self.solid, self.solid_momentum, self.fixed_solid, self.z_face, self.shape, self.settings.min_porosity, self.eps,
            self.solid_flux, self.mobile_fraction, self.rise], device=d)
        launches["bed"] = record_launch(kernels.view_bed, dim=(self.columns, self.nz), inputs=[
            self.stencils, self.eps, self.rise, self.zero_profile, self.constants, self.seen_eps,
            self.seen_rise], device=d)
        launches["flow"] = record_launch(kernels.view_flow, dim=(self.columns, self.nz), inputs=[
            self.stencils, self.u_centre, self.v_centre, self.w_centre, self.eps, self.vertical_gradient,
            self.zero_profile, self.constants, self.seen_velocity, self.seen_gradient], device=d)
        view = kernels.GridView()
        view.z_face, view.z_centre, view.shape, view.forcing, view.clock = self.z_face, self.z_centre, self.shape, self.table, self.clock
        view.density = self.settings.density
        view.seen_eps, view.seen_velocity, view.pressure_gradient, view.seen_gradient = (
            self.seen_eps, self.seen_velocity, self.pressure_gradient, self.seen_gradient)
        view.node_drag, view.node_source = (sums.sums for sums in self._node_sums)
        s = self.settings
        launches["exchange"] = record_launch(self._exchange, dim=threads, inputs=[
            x, v, radius, view, s.density, s.density * s.kinematic_viscosity, exchanged(g), g.per_thread], device=d)

    def update_porosity(self, *, keep_old: bool = True) -> None:
        """ε and the solid flux from the attached grains (the grid needs no previous ε)."""
        self._launches["deposit"].launch()
        self._total(self._solid_sums, self._momentum_sums)
        self._launches["finish"].launch()
        self._launches["bed"].launch()
        if self._recorded_dt is None:
            # before the first step: the centres' velocity, for the first exchange
            wp.launch(kernels.centre_fields, dim=(self.columns, self.nz), inputs=[
                self.z_face, self.z_centre, self.shape, self.p, self.x_faces, self.y_faces, self.z_faces, self.u_centre,
                self.v_centre, self.w_centre, self.pressure_gradient, self.vertical_gradient], device=self.device)

    def exchange(self) -> None:
        """What the grains see of the flow at every node, then the exchange."""
        self._launches["flow"].launch()
        self._launches["exchange"].launch()
        self._total(*self._node_sums)

    def drag_on_fluid(self) -> np.ndarray:
        """Σ_n (S_n − K_n ū_n) [N]: the grains' drag on the fluid as the last exchange left it on the
        nodes, ū_n the velocity the nodes' spreading sphere averages (its transpose spreads them)."""
        drag, source, u = self.node_drag.numpy(), self.node_source.numpy(), self.seen_velocity.numpy()
        return (source - drag[..., None] * u).sum(axis=(0, 1))

    def momentum_exchange(self, granular) -> tuple[np.ndarray, np.ndarray]:
        """(drag of the fluid on all grains, drag of the grains on the fluid) [N] at the last
        exchange; every grain is in the grid, so they cancel to round-off."""
        g = granular
        drag = g.drag_coefficient.numpy()[:, None] * (g.fluid_velocity.numpy() - g.v.numpy())
        return drag.sum(axis=0), self.drag_on_fluid()

    # --- the state the output, the checks and the tests read -----------------------------------

    def velocity(self) -> np.ndarray:
        """u at the cell centres, (nz, ny, nx) [m/s]."""
        return self.u_centre_now().reshape(self.ny, self.nx, self.nz).transpose(2, 0, 1)

    def u_centre_now(self) -> np.ndarray:
        u = self.x_faces.u.numpy().reshape(self.ny, self.nx, self.nz)
        return (0.5 * (u + np.roll(u, -1, axis=1))).reshape(self.columns, self.nz)

    def floor_shear_stress(self) -> float:
        """τ_0 [Pa] of the last step, the mean over the x-face columns."""
        return float(self.x_faces.status.numpy()[:, 0].mean())

    def pressure_iterations(self) -> tuple[int, float]:
        """(iterations the last pressure solve took, its relative residual ‖r‖/‖b‖); iterations is
        max_pressure_iterations when it did not converge."""
        table = self.solver_table.numpy()
        norm = float(self.rhs_norm.numpy()[0])
        done = np.flatnonzero(table[:, pressure.DONE] != 0.0)
        row = int(done[0]) if done.size else table.shape[0] - 1
        residual = math.sqrt(table[row, pressure.RR] / norm) if norm > 0.0 else 0.0
        return (row if done.size else self.settings.max_pressure_iterations), residual

    def check_health(self, dt_fluid: float, time: float, iteration: int) -> None:
        """Stop on a value that is not finite, an unconverged pressure solve, or a broken limit of
        the explicit advection or horizontal diffusion, naming the quantity and the cell."""
        fields = [("u", self.x_faces.u), ("v", self.y_faces.u), ("w", self.z_faces.u), ("p", self.p)]
        if closure_laws.closures[self.settings.closure].needs_k_omega:
            fields += [("k", self.x_faces.k), ("omega", self.x_faces.omega)]
        for name, array in fields:
            values = array.numpy()
            bad = ~np.isfinite(values)
            if bad.any():
                col, k = np.unravel_index(int(np.flatnonzero(bad)[0]), values.shape)
                i, j = int(col) % self.nx, int(col) // self.nx
                raise InstabilityError(
                    f"t = {time:.6g} s (step {iteration}): grid {name} is not finite at cell ({i}, {j}, {int(k)}) "
                    f"(z = {self.faces[min(int(k), self.nz)]:.4g} m)",
                    time=time, iteration=iteration, quantity=f"fluid {name}", index=int(col),
                )
        taken, residual = self.pressure_iterations()
        if taken >= self.settings.max_pressure_iterations:
            raise InstabilityError(
                f"t = {time:.6g} s (step {iteration}): the grid's pressure solve did not converge in {taken} iterations "
                f"(relative residual {residual:.2e} > {self.settings.pressure_tolerance:.1e}): raise grid.max_pressure_iterations "
                "or lower time.dt",
                time=time, iteration=iteration, quantity="pressure", index=None,
            )
        shape = self.shape
        speed = max(np.abs(self.x_faces.u.numpy()).max() / shape.dx, np.abs(self.y_faces.u.numpy()).max() / shape.dy)
        nu = self.settings.kinematic_viscosity + self.x_faces.nu_t.numpy().max()
        spacing = min(shape.dx if self.nx > 1 else math.inf, shape.dy if self.ny > 1 else math.inf)
        limits = [("advection CFL |u| dt/dx", speed * dt_fluid if spacing < math.inf else 0.0, 1.0),
                  ("horizontal diffusion number nu_e dt/dx^2", nu * dt_fluid / spacing**2, 0.25)]
        for label, value, limit in limits:
            if value > limit:
                raise InstabilityError(
                    f"t = {time:.6g} s (step {iteration}): grid {label} = {value:.3g} exceeds {limit}: "
                    "lower time.dt or coupling.fluid_every, or widen grid.cell_size_x",
                    time=time, iteration=iteration, quantity=label, index=None,
                )

    # --- state and output -----------------------------------------------------------------------

    def _state_arrays(self) -> dict[str, object]:
        """What the next step needs and cannot remake; the warm start p' included, so a restart
        continues to the bit."""
        state = {"p": self.p, "node_drag": self.node_drag, "node_source": self.node_source}
        for label, faces in (("x", self.x_faces), ("y", self.y_faces), ("z", self.z_faces)):
            for name in ("u", "nu_t", "k", "omega", "status"):
                state[f"{label}_{name}"] = getattr(faces, name)
        return state

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.arange(self.nx) + 0.5) * self.shape.dx, self.centres.copy()

    def cell_edges(self) -> tuple[np.ndarray, np.ndarray]:
        return np.arange(self.nx + 1) * self.shape.dx, self.faces.copy()

    def _y_average(self, values: np.ndarray) -> np.ndarray:
        """(columns, nz) → (nz, nx), averaged over y."""
        return values.reshape(self.ny, self.nx, -1).mean(axis=0).T.copy()

    def fields(self) -> dict[str, np.ndarray]:
        """(nz, nx) fields at the centres, averaged over y, keyed as in FIELDS."""
        w = self.z_faces.u.numpy()
        nu_t = self.x_faces.nu_t.numpy()
        return {
            "u": self._y_average(self.u_centre_now()),
            "w": self._y_average(0.5 * (w[:, 1:] + w[:, :-1])),
            "p": self._y_average(self.p.numpy()),
            "porosity": self._y_average(self.eps.numpy()),
            "eddy_viscosity": self._y_average(0.5 * (nu_t[:, 1:] + nu_t[:, :-1])),
        }

    def floor_fields(self) -> dict[str, np.ndarray]:
        """(nx,) fields at the floor, keyed as in FLOOR_FIELDS: each column's stress, the mean of
        its two x faces', averaged over y."""
        tau = self.x_faces.status.numpy()[:, :1].reshape(self.ny, self.nx, 1)
        return {"floor_shear_stress": self._y_average((0.5 * (tau + np.roll(tau, -1, axis=1))).reshape(self.columns, 1))[0]}


ATTACH_LAUNCHES = ("deposit", "finish", "bed", "flow", "exchange")
"""The launches ``attach`` records (the porosity, the bed view, the exchange)."""
PRESSURE_ITERATION = ("apply", "update", "coarse", "finish", "direction")
"""The launches of one conjugate-gradient iteration: the first (without "apply") named NAME_start,
each later one replayed together as "iteration" + its number while the solve is pending."""


def pressure_iterations(count: int):
    """(n, name suffix, launch names) of the recorded conjugate-gradient iterations: n = −1
    ("_start") preconditions the first residual, and each of the ``count`` later ones applies the
    operator first; the step replays and ``_record`` records them in this one order."""
    yield -1, "_start", PRESSURE_ITERATION[1:]
    for n in range(count):
        yield n, str(n), PRESSURE_ITERATION


@functools.cache
def predict_kernel(closure: str):
    return kernels.make_predict_horizontal(closure_laws.closures[closure].update)
