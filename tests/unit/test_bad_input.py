"""Bad input of every kind gets one clear line, exit 2, no traceback, and changes nothing.

The fuzz is generated from the case schema: every key of every preset, so a new key is fuzzed
without anyone adding it here. Each bad value must be refused with the key named in the message.
"""

import hashlib
import math
import typing
from pathlib import Path

import pytest
import tomli_w
from pydantic import BaseModel

from conftest import small_case
from wavebed.cli import EXIT_INPUT, main
from wavebed.config import Case
from wavebed.presets import preset_case, presets, render_case

# values wrong for any key whatever its type: never finite numbers, zero denominators, absurd
# magnitudes, tables where a value goes
ALWAYS_BAD = [math.inf, -math.inf, math.nan, "1/0", "inf", 1e300, -1e300, {"table": 1}]


def leaf_keys(model: type[BaseModel], prefix: str = ""):
    """(dotted key, field) of every value of the schema (sections recursed into)."""
    for name, field in model.model_fields.items():
        annotation = field.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            yield from leaf_keys(annotation, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", field


def _base_types(annotation) -> set:
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is typing.Annotated:
        return _base_types(args[0])
    if args and typing.get_origin(annotation) is not typing.Literal:
        return set().union(*(_base_types(a) for a in args))
    return {typing.get_origin(annotation) or annotation}


def _lower_bound(field):
    """(value, "gt" or "ge") of a key's tightest lower bound, read from its constraints."""
    import annotated_types as at

    found = None

    def visit(annotation):
        for arg in typing.get_args(annotation):
            visit(arg)
        for marker in getattr(annotation, "__metadata__", ()):
            collect(marker)

    def collect(marker):
        nonlocal found
        for kind, name in ((at.Gt, "gt"), (at.Ge, "ge")):
            if isinstance(marker, kind) and (found is None or getattr(marker, name) > found[0]):
                found = (getattr(marker, name), name)

    for marker in field.metadata:
        collect(marker)
    visit(field.annotation)
    return found


def bad_values(field) -> list:
    """The values a key must refuse, by what kind of value it takes."""
    kinds = _base_types(field.annotation)
    values = list(ALWAYS_BAD)
    if bool in kinds:
        values += [1, "yes"]
    else:
        values += [True]
    if kinds & {int, float}:
        values += ["nonsense", "5 kg/s^3"]
        low = _lower_bound(field)
        if low is not None:  # just below the allowed range, where a sign or a zero is wrong
            values += [low[0] - 1.0] if low[0] >= 0 else []
            values += [low[0]] if low[1] == "gt" else []
    if kinds <= {str, type(None)} and field.metadata == [] and not typing.get_args(field.annotation)[1:]:
        values = [v for v in values if not isinstance(v, str)]  # free text: any string is a name
    if list in kinds:
        values += [["nonsense"]]
    return values


def set_key(data: dict, dotted: str, value) -> dict:
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    *sections, last = dotted.split(".")
    target = data
    for section in sections:
        target[section] = dict(target.get(section, {}))
        target = target[section]
    target[last] = value
    return data


def _toml(data: dict) -> str:
    """TOML with inf and nan (tomli_w writes them), None left out (TOML has no null)."""

    def clean(value):
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items() if v is not None}
        return value

    return tomli_w.dumps(clean(data))


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()}


CASES = [(preset, key, value) for preset in presets.names() for key, field in leaf_keys(Case) for value in bad_values(field)]


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    made = {}
    for preset in presets.names():
        folder = root / preset
        (folder / "out").mkdir(parents=True)
        (folder / "out" / "particles.nc").write_bytes(b"an earlier run's output")
        made[preset] = (folder, preset_case(preset).model_dump(mode="json"))
    return made


@pytest.mark.parametrize("preset", presets.names())
def test_every_key_of_every_preset_refuses_bad_values(preset, folders, capsys):
    folder, base = folders[preset]
    keys = [(key, value) for p, key, value in CASES if p == preset]
    assert len(keys) > 400 / len(presets.names())
    failures = []
    for key, value in keys:
        path = folder / "case.toml"
        path.write_text(_toml(set_key(base, key, value)))
        before = snapshot(folder)
        code = main(["check", str(path)])
        err = capsys.readouterr().err
        if code != EXIT_INPUT or "Traceback" in err or key not in err or snapshot(folder) != before:
            failures.append(f"{key} = {value!r}: exit {code}: {err.strip()[:200]}")
    assert not failures, f"{len(failures)} of {len(keys)} bad values not refused cleanly:\n" + "\n".join(failures[:30])


@pytest.mark.parametrize("preset", ["tunnel", "tunnel-3d", "oda1995-a"])
def test_every_bad_value_is_refused_by_run_before_anything_is_written(preset, folders, capsys):
    """The same fuzz through `wavebed run` into a folder that holds an earlier run: exit 2, the key
    named, and no file made or changed (the run fails before its folder or bed is touched)."""
    folder, base = folders[preset]
    failures = []
    for key, value in [(key, value) for p, key, value in CASES if p == preset]:
        path = folder / "case.toml"
        path.write_text(_toml(set_key(base, key, value)))
        before = snapshot(folder)
        code = main(["run", str(path), "-o", str(folder / "out"), "-q", "--overwrite", "--end-time", "1e-4 s"])
        err = capsys.readouterr().err
        if code != EXIT_INPUT or "Traceback" in err or key not in err or snapshot(folder) != before:
            failures.append(f"{key} = {value!r}: exit {code}: {err.strip()[:200]}")
    assert not failures, f"{len(failures)} bad values not refused cleanly by run:\n" + "\n".join(failures[:30])


def tiny_values():
    """(key, value): 1e-9 for every length, time and number key (1 for a count), where a value
    too small to mean anything must give a valid case or one line naming the key, never an
    internal error, a hang or an allocation the machine cannot hold."""
    for key, field in leaf_keys(Case):
        kinds = _base_types(field.annotation)
        if kinds & {int, float} and bool not in kinds:
            yield key, (1 if int in kinds and float not in kinds else 1e-9)


@pytest.mark.parametrize("preset", ["tunnel", "tunnel-3d", "oda1995-a"])
def test_tiny_values_of_every_key_are_valid_or_refused_naming_the_key(preset, folders, capsys):
    import time

    folder, base = folders[preset]
    failures = []
    for key, value in tiny_values():
        data = set_key(base, key, value)
        if key == "grains.count":
            data["grains"].pop("layers", None)
        path = folder / "case.toml"
        path.write_text(_toml(data))
        start = time.monotonic()
        code = main(["check", str(path)])
        err = capsys.readouterr().err
        took = time.monotonic() - start
        if code not in (0, EXIT_INPUT) or "internal error" in err or (code == EXIT_INPUT and key not in err) or took > 10:
            failures.append(f"{key} = {value!r}: exit {code} in {took:.1f} s: {err.strip()[:200]}")
    assert not failures, f"{len(failures)} tiny values not handled:\n" + "\n".join(failures)


def test_the_fuzz_covers_every_key_of_the_schema():
    assert {key for _, key, _ in CASES} == {key for key, _ in leaf_keys(Case)}
    assert len(CASES) > 700


@pytest.mark.parametrize(
    "text, message",
    [
        (b"\xff\xfe[grains]\n", "not a UTF-8 text file"),
        (b"[grains\ncount = 3\n", "not valid TOML"),
        (b"[grains]\ncount = 3\ncount = 4\n", "not valid TOML"),
    ],
)
def test_a_broken_case_file_is_named(tmp_path, capsys, text, message):
    path = tmp_path / "case.toml"
    path.write_bytes(text)
    assert main(["check", str(path)]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert str(path) in err and message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_missing_case_file_is_named(tmp_path, capsys):
    assert main(["check", str(tmp_path / "none.toml")]) == EXIT_INPUT
    assert "none.toml: cannot read the case file" in capsys.readouterr().err


def small_case_file(tmp_path, **sections) -> Path:
    case = small_case(tmp_path, **sections)
    path = tmp_path / "case.toml"
    path.write_text(render_case(case))
    return path


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--end-time", "-1 s"], "--end-time: time.end_time = '-1 s': Input should be greater than 0"),
        (["--end-time", "1 kg"], "--end-time: time.end_time = '1 kg'"),
        (["--end-time", "inf s"], "--end-time: time.end_time"),
        (["--device", "gpu"], "--device: device = 'gpu': unknown device 'gpu'"),
    ],
)
def test_run_options_are_validated_like_case_keys(tmp_path, capsys, argv, message):
    path = small_case_file(tmp_path)
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q", *argv]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "out").exists() and not (tmp_path / "bed.nc").exists()


def test_a_cuda_device_that_is_not_there_is_one_line(tmp_path, capsys):
    import warp as wp

    if wp.is_cuda_available():
        pytest.skip("this machine has a CUDA device")
    path = small_case_file(tmp_path)
    assert main(["check", str(path), "--device", "cuda"]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert "device = 'cuda': no CUDA device here" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--depth", "5 cm", "--period", "2 s", "--steepness", "0"], "--steepness '0': Input should be greater than 0"),
        (["--depth", "-5 cm", "--period", "2 s"], "--depth '-5 cm': Input should be greater than 0"),
        (["--depth", "5 cm", "--period", "2 s", "--diameter", "-1 mm"], "--diameter '-1 mm'"),
        (["--depth", "5 cm", "--period", "2 s", "--relative-density", "0.9"], "--relative-density 0.9: allowed > 1"),
        (["--depth", "5 cm", "--period", "2 s", "--relative-density", "nan"], "not a finite number"),
        (["--depth", "1e9 m", "--period", "2 s"], "--depth '1e9 m'"),
        (["--depth", "5 m", "--period", "1e-9 s"], "--period '1e-9 s'"),
        (["--depth", "1000 m", "--period", "0.5 s"], "deep water"),
    ],
)
def test_threshold_options_are_checked(capsys, argv, message):
    code = None
    try:
        code = main(["threshold", *argv])
    except SystemExit as exit:  # argparse's own refusal of a malformed option
        code = exit.code
    err = capsys.readouterr().err
    assert code == EXIT_INPUT and message in err and "Traceback" not in err and "complex" not in err


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A small case with its bed and a short run, to spoil copies of."""
    tmp = tmp_path_factory.mktemp("made")
    path = small_case_file(tmp, bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0}, time={"end_time": 0.01})
    assert main(["bed", str(path), "-q"]) == 0
    assert main(["run", str(path), "-o", str(tmp / "out"), "-q"]) == 0
    return path


def _copy_case(made: Path, tmp_path: Path, bed: Path) -> Path:
    import tomllib

    data = tomllib.loads(made.read_text())
    data["bed"]["file"] = str(bed)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def _spoil_bed(kind: str, good: Path, bad: Path) -> None:
    import xarray as xr

    if kind == "empty":
        bad.write_bytes(b"")
    elif kind == "truncated":
        bad.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    elif kind == "another format":
        bad.write_text("x,y,z\n1,2,3\n")
    elif kind in ("lacks variables", "forged fingerprint"):
        with xr.open_dataset(good) as ds:
            ds = ds.load()
        if kind == "lacks variables":
            ds = ds.drop_vars(["contact_spring", "wall_spring"])
        else:  # another case's grains under this case's fingerprint, as a copied attribute gives
            ds = ds.isel(particle=slice(0, ds.sizes["particle"] - 5))
        ds.to_netcdf(bad)


@pytest.mark.parametrize(
    "kind, message",
    [
        ("empty", ": empty"),
        ("truncated", "not a readable NetCDF file"),
        ("another format", "not a readable NetCDF file"),
        ("lacks variables", "lacks contact_spring, wall_spring"),
        ("forged fingerprint", "does not hold this case's grains (55 mobile grains, the case 60"),
    ],
)
def test_a_bad_bed_file_is_named_with_what_is_wrong(made, tmp_path, capsys, kind, message):
    bed = tmp_path / "bed.nc"
    _spoil_bed(kind, made.parent / "bed.nc", bed)
    path = _copy_case(made, tmp_path, bed)
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q"]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and str(bed) in err, err


def test_a_bed_made_for_another_case_names_the_keys(made, tmp_path, capsys):
    path = _copy_case(made, tmp_path, made.parent / "bed.nc")
    path.write_text(path.read_text().replace("[contact]", "[contact]\nfriction = 0.3", 1).replace("\nfriction = 0.57", "\n#", 1))
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q"]) == EXIT_INPUT
    assert "was made for another case (differs in: contact.friction)" in capsys.readouterr().err


@pytest.mark.parametrize("kind, message", [
    ("truncated", "cannot be read (truncated or damaged)"),
    ("lacks keys", "lacks"),
    ("foreign", "not a wavebed checkpoint"),
])
def test_a_bad_checkpoint_is_named_and_an_older_good_one_used(made, tmp_path, capsys, kind, message):
    import shutil

    import numpy as np

    out = tmp_path / "out"
    shutil.copytree(made.parent / "out", out)
    files = sorted((out / "checkpoints").glob("*.npz"))
    newest = files[-1]
    if kind == "truncated":
        newest.write_bytes(newest.read_bytes()[:1000])
    elif kind == "lacks keys":
        with np.load(newest) as data:
            kept = {k: data[k] for k in data.files if k != "model/grains/x"}
        np.savez(newest, **kept)
    else:
        np.savez(newest, something=np.arange(3))
    path = made  # the same case, continued further
    code = main(["run", str(path), "-o", str(out), "-q", "--restart", str(newest), "--end-time", "15 ms"])
    err = capsys.readouterr().err
    assert code == EXIT_INPUT and message in err and str(newest) in err and "Traceback" not in err, err
    # from the folder, the newest readable checkpoint is used instead, and the skip is reported
    assert main(["run", str(path), "-o", str(out), "-q", "--restart", "--end-time", "15 ms"]) == 0
    assert "skipped damaged checkpoints" in capsys.readouterr().err


def test_a_checkpoint_of_another_case_is_refused(made, tmp_path, capsys):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(made.parent / "out", out)
    other = tmp_path / "other.toml"
    other.write_text(made.read_text().replace("[waves]", "[waves]\nperiod = 1.5", 1).replace("\nperiod = 2.0", "\n#", 1))
    assert main(["run", str(other), "-o", str(out), "-q", "--restart", "--end-time", "15 ms"]) == EXIT_INPUT
    assert "belongs to another case (differs in: waves.period)" in capsys.readouterr().err


def test_a_checkpoint_from_before_a_key_existed_continues(made, tmp_path, capsys):
    # a checkpoint written before a key was added (here contact.rolling, at its default) continues
    import json
    import shutil

    import numpy as np

    from wavebed.output.checkpoint import checkpoints

    out = tmp_path / "out"
    shutil.copytree(made.parent / "out", out)
    for path in checkpoints(out):
        with np.load(path, allow_pickle=False) as data:
            content = {k: data[k] for k in data.files}
        header = json.loads(str(content["header"]))
        recorded = json.loads(header["run_case"])
        del recorded["contact"]["rolling"]
        header.update(run_case=json.dumps(recorded), run_fingerprint="0123456789abcdef")
        content["header"] = np.array(json.dumps(header))
        np.savez(path, **content)
    assert main(["run", str(made), "-o", str(out), "-q", "--restart", "--end-time", "15 ms"]) == 0, capsys.readouterr().err


def test_output_paths_that_cannot_hold_a_run(made, tmp_path, capsys):
    (tmp_path / "a_file").write_text("not a folder")
    for output, message in [(tmp_path / "a_file", "a file of that name exists"), (tmp_path / "a_file" / "below", "lies below a file")]:
        assert main(["run", str(made), "-o", str(output), "-q"]) == EXIT_INPUT
        assert message in capsys.readouterr().err
    (tmp_path / "dir" / "particles.nc").mkdir(parents=True)
    assert main(["run", str(made), "-o", str(tmp_path / "dir"), "-q"]) == EXIT_INPUT
    assert "particles.nc: is a folder" in capsys.readouterr().err
    assert main(["analyze", str(tmp_path / "dir")]) == EXIT_INPUT
    assert "is a folder, not the run's particle output file" in capsys.readouterr().err
    assert (tmp_path / "a_file").read_text() == "not a folder"


def test_a_scheduler_that_does_not_answer_is_one_line_within_the_timeout(made, tmp_path, capsys):
    import socket
    import time

    with socket.socket() as free:
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    start = time.monotonic()
    code = main(["sweep", str(made), "--set", "waves.steepness=1/60", "-o", str(tmp_path / "sweep"), "-q",
                 "--scheduler", f"tcp://127.0.0.1:{port}", "--scheduler-timeout", "2"])
    err = capsys.readouterr().err
    assert code == EXIT_INPUT and f"--scheduler tcp://127.0.0.1:{port}: no Dask scheduler answered within 2 s" in err
    assert time.monotonic() - start < 20 and "Traceback" not in err


def test_nothing_about_cuda_is_said_unless_asked():
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-m", "wavebed.cli", "threshold", "--depth", "5 cm", "--period", "2 s"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and "CUDA" not in result.stderr + result.stdout
