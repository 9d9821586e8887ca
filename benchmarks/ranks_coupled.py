"""Benchmark: coupled runs on 1 and 2 MPI ranks, as users run them (``wavebed run`` and ``mpiexec -n 2
wavebed run`` of a preset): the 3D sheet-flow tunnel (``tunnel-3d``) and Frey's flume (``frey2014``),
both coupled to the water column, or to another fluid (``--fluid grid``). Prints the wall time of the stepping (the ``done:`` line) and the
speed-up of 2 ranks over 1 (the target is 1.7), each the best of ``--repeats``.

    python benchmarks/ranks_coupled.py                   # both presets, 0.2 s of flow each
    python benchmarks/ranks_coupled.py --scale 10        # the tunnel widened 10 times (about 20,000 grains)
    python benchmarks/ranks_coupled.py --presets tunnel-3d --fluid grid   # the extended grid, held whole by each rank
    python benchmarks/ranks_coupled.py --short           # a quick check that it runs
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from wavebed.parallel.communicator import mpiexec_command


def wavebed(*arguments: str, ranks: int = 1) -> str:
    command = [sys.executable, "-m", "wavebed.cli", *arguments] if ranks == 1 else mpiexec_command(ranks, list(arguments))
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}")
    return result.stdout


def stepping_seconds(case: Path, output: Path, ranks: int, end_time: float) -> tuple[float, int]:
    done = wavebed("run", str(case), "-o", str(output), "--overwrite", "--end-time", f"{end_time}", "-q", ranks=ranks)
    seconds, steps = re.search(r"(\d+) steps in ([0-9.]+) s", done).group(2, 1)
    return float(seconds), int(steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--presets", nargs="+", default=["tunnel-3d", "frey2014"])
    parser.add_argument("--end-time", type=float, default=0.2, help="simulated seconds of each run (default 0.2)")
    parser.add_argument("--scale", type=float, help="widen the preset's bed this many times (wavebed init --scale)")
    parser.add_argument("--fluid", help="couple the grains to this fluid instead of the preset's (coupling.fluid)")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--short", action="store_true", help="tunnel-3d only, 0.02 s, 10 layers")
    args = parser.parse_args()
    presets = ["tunnel-3d"] if args.short else args.presets
    end_time = 0.02 if args.short else args.end_time
    repeats = 1 if args.short else args.repeats
    print(f"{'preset':>10s} {'grains':>7s} {'steps':>6s} {'1 rank [s]':>11s} {'2 ranks [s]':>12s} {'speed-up':>9s} (target 1.7; ratio = 1 rank / 2 ranks)")
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        for preset in presets:
            case = folder / f"{preset}.toml"
            wavebed("init", preset, str(case), *(["--scale", f"{args.scale:g}"] if args.scale else []))
            if args.short:
                case.write_text(case.read_text().replace("layers = 40.0", "layers = 10.0"))
            if args.fluid:
                case.write_text(re.sub(r'^fluid = "\w+"', f'fluid = "{args.fluid}"', case.read_text(), count=1, flags=re.M))
            wavebed("bed", str(case), "-q")
            one = two = float("inf")
            for _ in range(repeats):
                seconds, steps = stepping_seconds(case, folder / "one", 1, end_time)
                one = min(one, seconds)
                seconds, _ = stepping_seconds(case, folder / "two", 2, end_time)
                two = min(two, seconds)
            import xarray as xr

            with xr.open_dataset(folder / "one" / "particles.nc", decode_times=False) as particles:
                grains = particles.sizes["particle"]
            fluid = re.search(r'^fluid = "(\w+)"', case.read_text(), flags=re.M).group(1)
            print(f"{preset:>10s} {grains:7d} {steps:6d} {one:11.2f} {two:12.2f} {one / two:9.2f}  ({fluid})")


if __name__ == "__main__":
    main()
