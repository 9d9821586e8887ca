"""Verification: the grains alone on 1–4 MPI ranks give the serial run's state to the bit.

Expected value: the serial run of the same bed, made by the same script without MPI. Why equality
holds (and so the tolerance is zero): each grain sums its contacts in its partners' global-id
order, from the same partner states, whatever rank or slot they sit in (wavebed.dem.kernels). The
beds flow down a slope, so grains cross sub-boxes (migrations, counted) and the periodic ends
(image counts), with rolling springs, walls and periodic y in 3D. Most list rebuilds are each
rank's own, between the redistributions that move grains between ranks (both counted): the
numbers do not depend on when the grains were redistributed either.
"""

from __future__ import annotations

import numpy as np
import pytest

from launching import HERE, launch

SCRIPT = str(HERE / "grains_run.py")
STEPS = "5000"
FIELDS = ("x", "v", "omega", "image")


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    folder = tmp_path_factory.mktemp("serial")
    runs = {}
    for bed in ("2d", "3d", "3d-walls"):
        launch(0, SCRIPT, bed, STEPS, str(folder / f"{bed}.npz"))
        runs[bed] = np.load(folder / f"{bed}.npz")
    return runs


SLOW = pytest.mark.slow
CASES = [("2d", 2), ("2d", 4), ("3d", 2), ("3d-walls", 3),
         pytest.param("2d", 1, marks=SLOW), pytest.param("2d", 3, marks=SLOW), pytest.param("3d", 3, marks=SLOW), pytest.param("3d", 4, marks=SLOW),
         pytest.param("3d-walls", 2, marks=SLOW), pytest.param("3d-walls", 4, marks=SLOW)]
"""Every bed on 1–4 ranks; the default suite takes a spread of them (on 2 cores 4 ranks oversubscribe)."""


@pytest.mark.parametrize("bed,ranks", CASES)
def test_decomposed_run_matches_serial_to_the_bit(serial, tmp_path, bed, ranks):
    out = tmp_path / "run.npz"
    launch(ranks, SCRIPT, bed, STEPS, str(out))
    run, reference = np.load(out), serial[bed]
    for name in FIELDS:
        assert np.array_equal(run[name], reference[name]), f"{name}: largest difference {np.abs(run[name] - reference[name]).max()}"
    assert int(run["rebuilds"]) == int(reference["rebuilds"]) > 20
    if ranks > 1:
        assert int(run["migrations"]) > 0, "no grain crossed a sub-box: the test would not see migration"
        # most rebuilds are each rank's own, within the ghost layer (parallel.grains.GHOST_LAYER_SKINS)
        assert 1 < int(run["redistributions"]) < int(run["rebuilds"]), (int(run["redistributions"]), int(run["rebuilds"]))
    if bed != "3d-walls":
        assert np.abs(reference["image"]).max() >= 1, "no grain crossed the periodic end"


def test_checkpoint_of_two_ranks_continues_on_one_and_three(tmp_path):
    """A 2-rank state after 2500 steps, continued 2500 steps on 1 and on 3 ranks, against 5000
    serial steps straight through."""
    launch(2, SCRIPT, "2d", "2500", str(tmp_path / "half.npz"), "--save-state", str(tmp_path / "state.npz"))
    launch(0, SCRIPT, "2d", STEPS, str(tmp_path / "straight.npz"))
    straight = np.load(tmp_path / "straight.npz")
    for ranks in (0, 3):
        out = tmp_path / f"continued{ranks}.npz"
        launch(ranks, SCRIPT, "2d", "2500", str(out), "--restart-from", str(tmp_path / "state.npz"))
        continued = np.load(out)
        for name in FIELDS:
            assert np.array_equal(continued[name], straight[name]), f"{ranks} ranks, {name}"


def test_a_grain_crossing_two_sub_boxes_in_one_rebuild_stops_every_rank_with_its_name(tmp_path):
    """On 4 ranks along x, a grain sent half the box (two sub-boxes) in its first step: the
    rebuild after it finds the grain beyond its neighbours, and every rank stops with one message
    naming it (none waits for the others)."""
    failed = launch(4, SCRIPT, "2d", "100", str(tmp_path / "out.npz"), "--kick", check=False)
    assert failed.returncode != 0
    assert "crossed more than one sub-box since the grains were last redistributed" in failed.stderr, failed.stderr[-2000:]
    assert not (tmp_path / "out.npz").exists()


def test_unordered_sums_on_two_ranks_agree_with_serial_to_round_off(tmp_path):
    """time.ordered_sums = false: each rank adds its pairs' reactions in its own order, so the
    numbers differ from the serial run's in the last bits, which 500 steps of a flowing bed grow
    to far below a grain's size (expected: the serial run of the same bed; tolerance 1e-9 m,
    a millionth of a diameter)."""
    launch(0, SCRIPT, "2d", "500", str(tmp_path / "serial.npz"), "--unordered")
    launch(2, SCRIPT, "2d", "500", str(tmp_path / "two.npz"), "--unordered")
    serial, two = np.load(tmp_path / "serial.npz"), np.load(tmp_path / "two.npz")
    assert np.abs(serial["x"] - two["x"]).max() < 1e-9


def test_an_unordered_two_rank_checkpoint_holds_the_full_list_and_continues_in_either_order(tmp_path):
    """Each rank of an unordered run keeps a half list (a pair with a ghost in its owned grain's
    row, each side on its own rank). Its checkpoint must still hold the full list: every pair in
    both rows, the two springs exact negatives (the laws are odd, and both sides see the same
    states). Saved after 2500 steps (the bed in contact), continued 500 steps on 1 rank with ordered and with unordered sums, the two agree to
    round-off (tolerance 1e-9 m, as above): an ordered model reads the rows as its own list, and a
    missing row would drop contacts until the next rebuild."""
    launch(2, SCRIPT, "2d", "2500", str(tmp_path / "half.npz"), "--unordered", "--save-state", str(tmp_path / "state.npz"))
    state = np.load(tmp_path / "state.npz")
    capacity = int(state["capacity"])
    count, rows = state["neighbor_count"], state["neighbors"].reshape(-1, capacity)
    springs = state["history"].reshape(-1, capacity, 3)
    i, k = np.nonzero(np.arange(capacity)[None, :] < count[:, None])
    j = rows[i, k]
    pairs = set(zip(i.tolist(), j.tolist()))
    assert pairs == {(b, a) for a, b in pairs}
    back = np.array([np.flatnonzero(rows[b, : count[b]] == a)[0] for a, b in zip(i, j)])
    assert np.any(springs[i, k] != 0.0) and np.array_equal(springs[j, back], -springs[i, k])
    for name, flags in (("ordered", ()), ("unordered", ("--unordered",))):
        launch(0, SCRIPT, "2d", "500", str(tmp_path / f"{name}.npz"), *flags, "--restart-from", str(tmp_path / "state.npz"))
    ordered, unordered = np.load(tmp_path / "ordered.npz"), np.load(tmp_path / "unordered.npz")
    assert np.abs(ordered["x"] - unordered["x"]).max() < 1e-9
