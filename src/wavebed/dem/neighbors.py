"""The Verlet neighbour list of the grain model: built on the device, grown when it overflows, the
contact springs carried to the new list."""

from __future__ import annotations


import warp as wp

from wavebed.dem import kernels
from wavebed.devices import record_launch

vec3 = wp.vec3d


class NeighborLists:
    """The neighbour list of :class:`~wavebed.dem.model.GranularModel`: its arrays and its rebuild."""

    def _new_lists(self, capacity: int):
        """(partner counts, partners, tangential springs, rolling springs) of a list of ``capacity``."""
        d = self.device
        return (
            wp.zeros(self.count, dtype=wp.int32, device=d),
            wp.zeros(self.count * capacity, dtype=wp.int32, device=d),
            wp.zeros(self.count * capacity, dtype=vec3, device=d),
            wp.zeros(self.count * capacity if self.rolling_springs else 1, dtype=vec3, device=d),
        )

    def _lists(self) -> tuple:
        return self.neighbor_count, self.neighbors, self.history, self.rolling_history

    def _allocate_lists(self, capacity: int) -> None:
        """The current list and a spare of the same capacity that the next build writes into."""
        self.neighbor_count, self.neighbors, self.history, self.rolling_history = self._new_lists(capacity)
        self._spare_lists = self._new_lists(capacity)
        self._build_launch = None
        self._allocate_pair_slots(capacity)

    def _new_slots(self) -> None:
        """After a build: each slot's other side (kernels.find_mirrors)."""
        self._mirror_launch.launch()

    def _allocate_pair_slots(self, capacity: int) -> None:
        """Each slot's other side, where the unordered force kernel leaves the pair's spring to the
        side that evaluates it (``own_side_springs``)."""
        d = self.device
        self.mirror = wp.full(self.count * capacity, -1, dtype=wp.int32, device=d)
        self._mirror_launch = record_launch(
            kernels.find_mirrors, dim=self.threads,
            inputs=[self.neighbor_count, self.neighbors, capacity, self.owned], outputs=[self.mirror, self.per_thread],
            device=d,
        )

    def _list_build(self, capacity: int, target):
        """The recorded launch that builds the list from the current one into ``target``."""
        return record_launch(
            kernels.build_neighbor_list,
            dim=self.threads,
            inputs=[
                self._grid.id, self.x, self.radius, self.fixed, self.gid, self.owned, self.skin, self.search_radius,
                self.domain, self.wall_point, self.wall_normal,
                self.neighbor_count, self.neighbors, self.history, self.rolling_history, self.capacity, capacity,
            ],
            outputs=[*target, self.near_walls, self.x_reference, self._most_neighbors, self.per_thread],
            device=self.device,
        )

    def build_neighbor_list(self) -> None:
        """Rebuild the Verlet list into the spare buffers, carrying contact histories over, and
        copy it back (so that a recorded step keeps pointing at it); if a grain has more partners
        than the capacity, grow both and build again."""
        self._grid.build(self.x, self.search_radius)
        capacity = self.capacity
        spare = self._spare_lists
        if self._build_launch is None:
            self._build_launch = self._list_build(capacity, spare)
        build = self._build_launch
        while True:
            self._most_neighbors.zero_()
            build.launch()
            most = int(self._most_neighbors.numpy()[0])
            if most <= capacity:
                break
            capacity = max(2 * capacity, most)
            spare = self._new_lists(capacity)
            build = self._list_build(capacity, spare)
        self.rebuilds += 1
        self._counters.zero_()
        if capacity == self.capacity:
            for current, built in zip(self._lists(), spare):
                wp.copy(current, built)
            self._new_slots()
            return
        self.capacity = capacity
        self.neighbor_count, self.neighbors, self.history, self.rolling_history = spare
        self._spare_lists = self._new_lists(capacity)
        self._build_launch = None
        self._allocate_pair_slots(capacity)
        self._new_slots()
        if self._recorded_dt is not None:
            # the recorded launches point at the old lists: record them again, mid-call too
            self._record(self._recorded_dt)
