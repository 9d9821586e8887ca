"""What the grain model saves and reads back: its state arrays for a checkpoint, its contacts with their
springs for a bed file, and the positions and velocities the output writes."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from wavebed.dem import kernels
from wavebed.dem.neighbors import NEIGHBOR_HEADROOM
from wavebed.errors import InitialStateError

vec3 = wp.vec3d


SLOT_STATE = ("neighbors", "history", "wall_history")
"""The arrays of a state that are per neighbour or wall slot, not per grain."""


def full_rows(count: np.ndarray, neighbors: np.ndarray, springs: list[np.ndarray], gid: np.ndarray):
    """A half list's rows (each pair in the row of the grain that evaluates it, ``kernels.computes_pair``)
    as a full list's, the layout a checkpoint keeps: each pair in both rows, each row's partners by
    global id, the other side's spring the negative. ``neighbors`` (grains, capacity), each of
    ``springs`` (grains, capacity, 3); returns (counts, partners, springs, capacity)."""
    grains, capacity = neighbors.shape
    i, k = np.nonzero(np.arange(capacity)[None, :] < count[:, None])
    j = neighbors[i, k]
    rows, partners = np.concatenate([i, j]), np.concatenate([j, i])
    order = np.lexsort((gid[partners], rows))
    rows, partners = rows[order], partners[order]
    full_count = np.bincount(rows, minlength=grains).astype(np.int32)
    width = max(int(full_count.max(initial=0)), 1)
    slot = np.arange(len(rows)) - np.repeat(np.cumsum(full_count) - full_count, full_count)
    full_partners = np.zeros((grains, width), np.int32)
    full_partners[rows, slot] = partners
    full_springs = []
    for spring in springs:
        both = np.concatenate([spring[i, k], -spring[i, k]])[order]
        wide = np.zeros((grains, width, 3))
        wide[rows, slot] = both
        full_springs.append(wide)
    return full_count, full_partners, full_springs, width


def half_rows(count: np.ndarray, neighbors: np.ndarray, springs: list[np.ndarray], owned: int, headroom: int):
    """A full list's rows kept to the partners each grain evaluates (``kernels.computes_pair``: j > i,
    or a ghost), in their order, with their springs: the unordered kernel's list, as its build makes
    it. Returns (counts, partners, springs, capacity), rows ``headroom`` slots wider than the longest."""
    grains, capacity = neighbors.shape
    listed = np.arange(capacity)[None, :] < count[:, None]
    evaluated = listed & ((neighbors > np.arange(grains)[:, None]) | (neighbors >= owned))
    order = np.argsort(~evaluated, axis=1, kind="stable")
    half_count = evaluated.sum(axis=1).astype(np.int32)
    width = int(half_count.max(initial=0)) + headroom
    kept = np.arange(width)[None, :] < half_count[:, None]
    pad = max(width - capacity, 0)
    partners = np.pad(np.take_along_axis(neighbors, order, axis=1), ((0, 0), (0, pad)))[:, :width]
    half_springs = [np.pad(np.take_along_axis(spring, order[:, :, None], axis=1), ((0, 0), (0, pad), (0, 0)))[:, :width]
                    * kept[:, :, None] for spring in springs]
    return half_count, np.where(kept, partners, 0).astype(np.int32), half_springs, width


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
        j, springs = neighbors[i, k], history[i, k]
        if self.half_neighbor_list:
            # each pair is in one row: the other side's spring is the negative (an owned grain's
            # own; a ghost's side is its owner's)
            mirrored = j < self.owned
            i, j, springs = (np.concatenate([i, j[mirrored]]), np.concatenate([j, i[mirrored]]),
                             np.concatenate([springs, -springs[mirrored]]))
        if not both_sides:
            lower = self.global_ids[i] < self.global_ids[j]
            i, j, springs = i[lower], j[lower], springs[lower]
        return i.astype(np.int32), j.astype(np.int32), springs

    def own_side_springs(self, rolling: bool = False) -> np.ndarray:
        """Every grain's springs in its own slots, (count, capacity, 3): with ordered sums each side
        of a pair keeps its own (the other's negative); the unordered kernel's half list has the
        pair in the row of the side that evaluates it alone (kernels.computes_pair)."""
        return (self.rolling_history if rolling else self.history).numpy().reshape(-1, self.capacity, 3).copy()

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
        """Everything a bit-for-bit restart needs, as host arrays. The list is saved full, whichever
        the model keeps (:func:`full_rows`), so that any model, serial or decomposed, ordered or not,
        continues from it."""
        state = {name: getattr(self, name).numpy().copy() for name in self._STATE}
        if self.rolling_springs:
            state.update({name: getattr(self, name).numpy().copy() for name in self._ROLLING_STATE})
        count, partners, springs, capacity = self.full_lists()
        state.update(neighbor_count=count, neighbors=partners.reshape(-1),
                     **{name: spring.reshape(-1, 3) for name, spring in springs.items()})
        state.update(scalar_state(self, capacity))
        return state

    def full_lists(self) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], int]:
        """The list as a full one, the layout a checkpoint keeps, whichever the model holds:
        (partner counts, partners (grains, capacity) by local index, the springs by array name
        ("history", and "rolling_history" where the rolling model keeps springs), capacity). Of
        a half list with ghosts (a rank's unordered model) the owned grains' rows are full: a
        pair with a ghost is in the row of the owned grain, and the ghost's owner lists its side."""
        names = ("history", "rolling_history") if self.rolling_springs else ("history",)
        springs = [self.own_side_springs(rolling=name == "rolling_history") for name in names]
        count, partners, capacity = self.neighbor_count.numpy().copy(), self.neighbors.numpy().reshape(-1, self.capacity).copy(), self.capacity
        if self.half_neighbor_list:
            count, partners, springs, capacity = full_rows(count, partners, springs, self.global_ids)
        return count, partners, dict(zip(names, springs)), capacity

    def _lists_of(self, state: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], int]:
        """The slot arrays of a saved state in this model's layout, and their capacity: a full list
        (a checkpoint's) kept to the half the unordered kernel lists (:func:`half_rows`); an
        earlier wavebed's half list as it is (it lists j > i, as the half list does)."""
        names = ("neighbors", "history") + (("rolling_history",) if self.rolling_springs else ())
        capacity = int(state["capacity"])
        lists = {name: np.asarray(state[name]) for name in names + ("neighbor_count",)}
        if self.half_neighbor_list and "full_neighbor_list" in state:
            springs = [lists[name].reshape(-1, capacity, 3) for name in names[1:]]
            count, partners, springs, capacity = half_rows(
                lists["neighbor_count"], lists["neighbors"].reshape(-1, capacity), springs, self.owned, NEIGHBOR_HEADROOM)
            lists = {"neighbor_count": count, "neighbors": partners.reshape(-1),
                     **{name: spring.reshape(-1, 3) for name, spring in zip(names[1:], springs)}}
        return lists, capacity

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        if state["x"].shape[0] != self.count:
            raise InitialStateError(
                f"checkpoint holds {state['x'].shape[0]} grains, the case {self.count}"
            )
        names = self._STATE + (self._ROLLING_STATE if self.rolling_springs else ())
        missing = [name for name in names if name not in state]
        if missing:
            raise InitialStateError(f"checkpoint lacks {', '.join(missing)}: it was written with another rolling model")
        lists, self.capacity = self._lists_of(state)
        self._allocate_lists(self.capacity)
        self._recorded_dt = None  # the recorded step pointed at the lists just replaced
        for name in names:
            target = getattr(self, name)
            wp.copy(target, wp.array(lists.get(name, state[name]), dtype=target.dtype, device=self.device))
        self.flag_springs()
        if "full_neighbor_list" not in state and not self.half_neighbor_list:
            self._complete_half_list()
        half_step_dt, gravity, background_damping, spin_damping = read_scalar_state(state)
        self.set_body_force(gravity, background_damping, spin_damping)
        self._half_step_dt = half_step_dt

    def _complete_half_list(self) -> None:
        """A checkpoint of an earlier wavebed holds a half list (partners j > i, the pair's spring
        in i's slot): list every pair from both sides, with −ξ in j's slot (the ordered sums' full list)."""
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
