"""The devices the kernels run on: "cpu", "cuda", "cuda:N". A device this machine does not have is
refused in one line, naming those it has."""

from __future__ import annotations

import warp as wp

from wavebed.errors import InitialStateError, WavebedError


def check_device(device: str) -> None:
    """Refuse, in one line, a device this machine does not have."""
    if device == "cpu":
        return
    if not wp.is_cuda_available():
        raise WavebedError(f"device = {device!r}: no CUDA device here (Warp finds no NVIDIA driver); use device = 'cpu'")
    names = [str(d) for d in wp.get_cuda_devices()]
    if device != "cuda" and device not in names:
        raise WavebedError(f"device = {device!r}: not on this machine; allowed: 'cpu', 'cuda', {', '.join(repr(n) for n in names)}")


def resolve_device(name: str):
    """The Warp device called ``name`` ("cpu", "cuda", "cuda:1"), or an error listing those there are."""
    try:
        return wp.get_device(name)
    except (RuntimeError, ValueError) as error:
        available = ", ".join(str(d) for d in wp.get_devices())
        raise InitialStateError(f"device {name!r} is not available here ({error}); available: {available}") from None


def rank_device(name: str, local_rank: int) -> str:
    """The device of one rank of a decomposed run: ``"cuda"`` is the node's GPU number local_rank
    (modulo the GPUs there are), one rank per GPU; any other name as given."""
    if name != "cuda" or not wp.is_cuda_available():
        return name
    return f"cuda:{local_rank % wp.get_cuda_device_count()}"


class _NoThreads:
    """The replay of a launch over no threads: Warp records none (``wp.launch`` returns None), and
    running it would have done nothing."""

    def launch(self) -> None:
        pass


def record_launch(kernel, dim, **arguments):
    """``wp.launch(kernel, dim, …, record_cmd=True)``: a launch recorded once and replayed each
    step, also over no threads (clear water, ``grains.count = 0`` over a plane floor, has no grain)."""
    launch = wp.launch(kernel, dim=dim, record_cmd=True, **arguments)
    return _NoThreads() if launch is None else launch


class ConditionalLaunches:
    """Recorded launches replayed one after another while ``condition[0]`` (an int32 on the
    device) is nonzero: a conditional node of a recorded graph, which skips them on the device;
    outside a graph the host reads the flag. For a loop unrolled to its longest (the grid's
    pressure iterations) whose later passes would only find that they have nothing to do."""

    def __init__(self, condition: wp.array, launches) -> None:
        self.condition, self.launches = condition, tuple(launches)

    def _replay(self) -> None:
        for recorded in self.launches:
            recorded.launch()

    def launch(self) -> None:
        wp.capture_if(self.condition, self._replay)
