"""What the grain model saves and reads back: its state arrays for a checkpoint, its contacts with their
springs for a bed file, and the positions and velocities the output writes."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from wavebed.dem import kernels
from wavebed.errors import InitialStateError

vec3 = wp.vec3d


class SavedState:
    """The state of :class:`~wavebed.dem.model.GranularModel` as arrays on the host."""

    def contacts(self, rolling: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pairs (i, j) with a live tangential spring and that spring ξ [m]; ``rolling``: those with
        a live rolling spring and its torque M_k [N m] (the "epsd" rolling model)."""
        count = self.neighbor_count.numpy()
        neighbors = self.neighbors.numpy().reshape(self.count, self.capacity)
        history = (self.rolling_history if rolling else self.history).numpy().reshape(self.count, self.capacity, 3)
        slot = np.arange(self.capacity)[None, :] < count[:, None]
        live = slot & np.any(history != 0.0, axis=2)
        i, k = np.nonzero(live)
        return i.astype(np.int32), neighbors[i, k].astype(np.int32), history[i, k]

    def set_contacts(self, i: np.ndarray, j: np.ndarray, history: np.ndarray, rolling: bool = False) -> None:
        """Load tangential (or ``rolling``) springs saved by :meth:`contacts` into the current list."""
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

    _STATE = (
        "x", "v", "omega", "force", "torque", "x_reference", "neighbor_count", "neighbors", "history", "wall_history",
        "near_walls", "external_force", "drag_coefficient", "fluid_velocity", "image",
    )
    _ROLLING_STATE = ("rolling_history", "wall_rolling_history")  # only where the rolling model keeps springs

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything a bit-for-bit restart needs, as host arrays."""
        state = {name: getattr(self, name).numpy().copy() for name in self._STATE}
        if self.rolling_springs:
            state.update({name: getattr(self, name).numpy().copy() for name in self._ROLLING_STATE})
        state["capacity"] = np.array(self.capacity)
        state["half_step_dt"] = np.array(np.nan if self._half_step_dt is None else self._half_step_dt)
        state["gravity"] = np.array(self.gravity)
        state["background_damping"] = np.array(self.background_damping)
        state["spin_damping"] = np.array(self.spin_damping)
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
        self.set_body_force(tuple(state["gravity"]), float(state["background_damping"]), float(state.get("spin_damping", 0.0)))
        half_step_dt = float(state["half_step_dt"])
        self._half_step_dt = None if math.isnan(half_step_dt) else half_step_dt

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
