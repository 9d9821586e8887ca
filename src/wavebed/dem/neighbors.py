"""The Verlet neighbour list of the grain model: built on the device, grown when it overflows, the
contact springs carried to the new list."""

from __future__ import annotations


import numpy as np
import warp as wp

from wavebed.dem import kernels
from wavebed.devices import record_launch

vec3 = wp.vec3d


INITIAL_NEIGHBOR_CAPACITY = 4
"""Slots a grain's row starts with; the first build widens them to what the bed needs."""


NEIGHBOR_HEADROOM = 2
"""Slots a widened row keeps beyond the most partners any grain has: a bed that packs closer as
it settles widens a few times, each a copy of the list, rather than at every rebuild."""


class NeighborLists:
    """The neighbour list of :class:`~wavebed.dem.model.GranularModel`: its arrays and its rebuild,
    in place (``kernels.build_neighbor_list``): a grain's row of ``capacity`` slots holds its
    partners and its side's springs, and no second list is kept for the next build. The list is
    full with ordered sums, half without (``half_neighbor_list``: each pair in the row of the grain
    that evaluates it; a settled 3D bed's rows 15 → 12 slots, its step 1.14× faster)."""

    def _new_lists(self, capacity: int):
        """(partner counts, partners, tangential springs, rolling springs) of a list of ``capacity``."""
        d = self.device
        return (
            wp.zeros(self.count, dtype=wp.int32, device=d),
            wp.zeros(self.count * capacity, dtype=wp.int32, device=d),
            wp.zeros(self.count * capacity, dtype=vec3, device=d),
            wp.zeros(self.count * capacity if self.rolling_springs else 1, dtype=vec3, device=d),
        )

    def _allocate_lists(self, capacity: int) -> None:
        """Empty lists of ``capacity`` slots a grain, and the build's scratch rows."""
        self.neighbor_count, self.neighbors, self.history, self.rolling_history = self._new_lists(capacity)
        # bit k: slot k's spring may not be zero (kernels.may_hold_spring); a widened row keeps its
        # slots in place, so the flags outlive it
        self.spring_flags = wp.zeros(self.count, dtype=wp.int32, device=self.device)
        self._lists_allocated(capacity)

    def _lists_allocated(self, capacity: int) -> None:
        """The build's scratch (a row of partners and springs for each kernel thread) and its
        recorded launch, for lists of ``capacity`` just allocated."""
        d, rows = self.device, self.threads * capacity
        self._scratch = (
            wp.zeros(rows, dtype=wp.int32, device=d),
            wp.zeros(rows, dtype=vec3, device=d),
            wp.zeros(rows if self.rolling_springs else 1, dtype=vec3, device=d),
        )
        self._build_launch = record_launch(
            kernels.build_neighbor_list,
            dim=self.threads,
            inputs=[
                self._grid.id, self.x, self.radius, self.fixed, self.gid, self.owned, self.skin, self.search_radius,
                self.domain, self.wall_point, self.wall_normal, capacity, *self._scratch,
            ],
            outputs=[self.neighbor_count, self.neighbors, self.history, self.rolling_history, self.near_walls, self.x_reference,
                     self._most_neighbors, self.spring_flags, self.per_thread, int(self.half_neighbor_list)],
            device=d,
        )

    def _widen_lists(self, capacity: int) -> None:
        """Rows of ``capacity`` slots, each grain's partners and springs kept at the front of its row.
        The rows are as wide as the grain with the most partners needs, plus ``NEIGHBOR_HEADROOM``
        (a settled 3D bed lists about 9 partners a grain, 13 at most): doubled, as before, the
        settled tunnel-3d bed's rows were 16 slots wide, where they are now 13 (84 bytes a grain
        less)."""
        old = self.capacity
        lists = self._new_lists(capacity)
        wp.copy(lists[0], self.neighbor_count)
        for current, wider in zip((self.neighbors, self.history, self.rolling_history), lists[1:]):
            if current.shape[0] == self.count * old:
                values = current.numpy().reshape((self.count, old) + current.numpy().shape[1:])
                widened = np.zeros((self.count, capacity) + values.shape[2:], values.dtype)
                widened[:, :old] = values
                wider.assign(widened.reshape((-1,) + values.shape[2:]))
        self.neighbor_count, self.neighbors, self.history, self.rolling_history = lists
        self.capacity = capacity
        self._lists_allocated(capacity)

    def flag_springs(self) -> None:
        """Flag the slots whose springs are not zero, after springs were written from the host."""
        wp.launch(kernels.flag_springs, dim=self.count,
                  inputs=[self.neighbor_count, self.history, self.rolling_history, self.capacity],
                  outputs=[self.spring_flags], device=self.device)

    def build_neighbor_list(self) -> None:
        """Rebuild the Verlet list in place, carrying contact histories over; if a grain has more
        partners than the capacity, widen every row (the grains that overflowed kept their old
        one) and build again."""
        self._grid.build(self.x, self.search_radius)
        widened = False
        while True:
            self._most_neighbors.zero_()
            self._build_launch.launch()
            most = int(self._most_neighbors.numpy()[0])
            if most <= self.capacity:
                break
            self._widen_lists(most + NEIGHBOR_HEADROOM)
            widened = True
        self.rebuilds += 1
        self._counters.zero_()
        if widened and self._recorded_dt is not None:
            # the recorded launches point at the old lists: record them again, mid-call too
            self._record(self._recorded_dt)
