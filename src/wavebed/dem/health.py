"""The grain model's checks: an initial state, a time step against the shortest contact, and a running
state (NaN, overlaps, grains leaving the domain), each naming the grain and what to change."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from wavebed.dem import kernels
from wavebed.dem.motion import motions
from wavebed.errors import InitialStateError, InstabilityError, TimeStepError
from wavebed.physics.collisions import effective_mass
from wavebed.dem.bodies import ParticleSet, close_pairs, pair_distance

vec3 = wp.vec3d


class HealthChecks:
    """The checks of :class:`~wavebed.dem.model.GranularModel`."""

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
        pairs = close_pairs(position, radius, self.box, 0.0)
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            gap = pair_distance(position, i, j, self.box) - radius[i] - radius[j]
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
            if depth.max(initial=-np.inf) > overlap_tolerance * 2.0 * radius.min(initial=np.inf):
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
        if not self.mobile.any():
            return  # clear water: fixed grains never touch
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
        if not self.mobile.any():
            return  # clear water: fixed grains cannot go astray
        x, v, overlap = self._health_arrays()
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

    def _health_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, half-step velocities, overlaps) of every grain, by global id."""
        return self.x.numpy(), self.v.numpy(), self.overlaps()

    # --- diagnostics and state ----------------------------------------------------------------

    def overlaps(self) -> np.ndarray:
        """Largest overlap of each grain with a listed partner or a wall now, as a fraction of the
        smaller diameter (0 where it touches nothing); each grain of a pair reports it."""
        ratio = wp.zeros(self.count, dtype=wp.float64, device=self.device)
        wp.launch(
            kernels.overlap_ratio,
            dim=self.count,
            inputs=[
                self.x, self.radius, self.neighbor_count, self.neighbors, self.capacity,
                self.near_walls, self.wall_point, self.wall_normal, self.domain,
            ],
            outputs=[ratio],
            device=self.device,
        )
        return ratio.numpy()

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy of the mobile grains [J]."""
        v, w = (array.numpy() for array in self._full_step_velocities())
        inertia = 0.4 * self.mass * (0.5 * self.diameter) ** 2
        m = self.mobile
        return float(
            0.5 * np.sum(self.mass[m] * np.sum(v[m] ** 2, axis=1))
            + 0.5 * np.sum(inertia[m] * np.sum(w[m] ** 2, axis=1))
        )
