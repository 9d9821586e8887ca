"""What the grain model saves and reads back: its state arrays for a checkpoint, its contacts with their
springs for a bed file, and the positions and velocities the output writes."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from wavebed.dem import kernels
from wavebed.errors import InitialStateError

vec3 = wp.vec3d


SLOT_STATE = ("neighbors", "history", "wall_history")
"""The arrays of a state that are per neighbour or wall slot, not per grain."""


def scalar_state(model, capacity: int) -> dict[str, np.ndarray]:
    """The parts of a grain model's state that are not per grain: the list's capacity and layout,
    the half-step dt, the body force's constants."""
    return {
        "capacity": np.array(capacity),
        "full_neighbor_list": np.array(1),
        "half_step_dt": np.array(np.nan if model._half_step_dt is None else model._half_step_dt),
        "gravity": np.array(model.gravity),
        "background_damping": np.array(model.background_damping),
        "spin_damping": np.array(model.spin_damping),
    }


def read_scalar_state(state: dict[str, np.ndarray]) -> tuple[float | None, tuple[float, ...], float, float]:
    """(half-step dt or None, gravity, settling rate, spin settling rate) of a saved state."""
    half_step_dt = float(state["half_step_dt"])
    return (None if math.isnan(half_step_dt) else half_step_dt, tuple(float(g) for g in state["gravity"]),
            float(state["background_damping"]), float(state.get("spin_damping", 0.0)))


class SavedState:
    """The state of :class:`~wavebed.dem.model.GranularModel` as arrays on the host."""

    def contacts(self, rolling: bool = False, both_sides: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pairs (i, j), i < j by global id, with a live tangential spring and i's spring ξ [m]
        (j's is −ξ); ``rolling``: those with a live rolling spring and i's torque M_k [N m] (the
        "epsd" rolling model). ``both_sides``: each owned grain's own springs, (j, i) too."""
        count = self.neighbor_count.numpy()[: self.owned]
        neighbors = self.neighbors.numpy().reshape(-1, self.capacity)[: self.owned]
        history = self.own_side_springs(rolling)[: self.owned]
        slot = np.arange(self.capacity)[None, :] < count[:, None]
        live = slot & np.any(history != 0.0, axis=2)
        i, k = np.nonzero(live)
        j = neighbors[i, k]
        if not both_sides:
            lower = self.global_ids[i] < self.global_ids[j]
            i, k, j = i[lower], k[lower], j[lower]
        return i.astype(np.int32), j.astype(np.int32), history[i, k]

    def own_side_springs(self, rolling: bool = False) -> np.ndarray:
        """Every grain's springs in its own slots, (count, capacity, 3): the unordered force kernel
        keeps a pair's spring in the slot of the side that evaluates it (kernels.computes_pair),
        and the other side's is its negative; the ordered one keeps both."""
        capacity = self.capacity
        stored = (self.rolling_history if rolling else self.history).numpy().reshape(-1, capacity, 3)
        springs = stored.copy()
        if not self.ordered_sums and not (rolling and not self.rolling_springs):
            owned = self.owned
            neighbors = self.neighbors.numpy().reshape(-1, capacity)[:owned]
            listed = np.arange(capacity)[None, :] < self.neighbor_count.numpy()[:owned, None]
            partner_evaluates = listed & (neighbors < owned) & (neighbors < np.arange(owned)[:, None])
            # the pair's slot on the evaluating side: i in the partner's own list (a full list has it)
            i, k = np.nonzero(partner_evaluates)
            j = neighbors[i, k]
            m = np.argmax(neighbors[j] == i[:, None], axis=1)
            springs[i, k] = -stored[j, m]
        return springs

    def set_contacts(self, i: np.ndarray, j: np.ndarray, history: np.ndarray, rolling: bool = False) -> None:
        """Load tangential (or ``rolling``) springs saved by :meth:`contacts` into the current list:
        ξ into i's slot for j, −ξ into j's slot for i."""
        history = np.asarray(history, np.float64).reshape(-1, 3)
        self.set_own_contacts(i, j, history, rolling)
        self.set_own_contacts(j, i, -history, rolling)

    def set_own_contacts(self, i: np.ndarray, j: np.ndarray, history: np.ndarray, rolling: bool = False) -> None:
        """Load springs into grain i's slot for j alone (each grain's own, as a rank receives them)."""
        if len(i) == 0:
            return
        wp.launch(
            kernels.set_contact_history,
            dim=len(i),
            inputs=[
                wp.array(np.asarray(i, np.int32), dtype=wp.int32, device=self.device),
                wp.array(np.asarray(j, np.int32), dtype=wp.int32, device=self.device),
                wp.array(np.asarray(history, np.float64).reshape(-1, 3), dtype=vec3, device=self.device),
                self.neighbor_count, self.neighbors, self.capacity,
            ],
            outputs=[self.rolling_history if rolling else self.history],
            device=self.device,
        )
        self.flag_springs()

    def set_wall_springs(self, springs: np.ndarray, rolling: bool = False) -> None:
        """The springs of every grain with every wall, (count, walls, 3) (a bed file's)."""
        target = self.wall_rolling_history if rolling else self.wall_history
        target.assign(np.asarray(springs, np.float64).reshape(-1, 3))

    _STATE = (
        "x", "v", "omega", "force", "torque", "x_reference", "neighbor_count", "neighbors", "history", "wall_history",
        "near_walls", "external_force", "drag_coefficient", "fluid_velocity", "image",
    )
    _ROLLING_STATE = ("rolling_history", "wall_rolling_history")  # only where the rolling model keeps springs

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything a bit-for-bit restart needs, as host arrays."""
        state = {name: getattr(self, name).numpy().copy() for name in self._STATE}
        state["history"] = self.own_side_springs().reshape(-1, 3)
        if self.rolling_springs:
            state.update({name: getattr(self, name).numpy().copy() for name in self._ROLLING_STATE})
            state["rolling_history"] = self.own_side_springs(rolling=True).reshape(-1, 3)
        state.update(scalar_state(self, self.capacity))
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        if state["x"].shape[0] != self.count:
            raise InitialStateError(
                f"checkpoint holds {state['x'].shape[0]} grains, the case {self.count}"
            )
        self.capacity = int(state["capacity"])
        self._allocate_lists(self.capacity)
        self._recorded_dt = None  # the recorded step pointed at the lists just replaced
        names = self._STATE + (self._ROLLING_STATE if self.rolling_springs else ())
        missing = [name for name in names if name not in state]
        if missing:
            raise InitialStateError(f"checkpoint lacks {', '.join(missing)}: it was written with another rolling model")
        for name in names:
            target = getattr(self, name)
            wp.copy(target, wp.array(state[name], dtype=target.dtype, device=self.device))
        self.flag_springs()
        if "full_neighbor_list" not in state:
            self._complete_half_list()
        half_step_dt, gravity, background_damping, spin_damping = read_scalar_state(state)
        self.set_body_force(gravity, background_damping, spin_damping)
        self._half_step_dt = half_step_dt

    def _complete_half_list(self) -> None:
        """A checkpoint of an earlier wavebed holds a half list (partners j > i, the pair's spring
        in i's slot): list every pair from both sides, with −ξ in j's slot."""
        pairs = [self.contacts(rolling=rolling, both_sides=True) for rolling in ((False, True) if self.rolling_springs else (False,))]
        self.build_neighbor_list()
        for rolling, (i, j, history) in zip((False, True), pairs):
            self.set_contacts(i, j, history, rolling=rolling)

    def positions(self) -> np.ndarray:
        return self.x.numpy().copy()

    def images(self) -> np.ndarray:
        """How many times each grain has crossed x = L (negative: x = 0): x + image L is unwrapped."""
        return self.image.numpy().copy()

    def velocities(self) -> np.ndarray:
        """Full-step grain velocities [m/s]."""
        return self._full_step_velocities()[0].numpy().copy()

    def angular_velocities(self) -> np.ndarray:
        """Full-step angular velocities [rad/s]."""
        return self._full_step_velocities()[1].numpy().copy()
