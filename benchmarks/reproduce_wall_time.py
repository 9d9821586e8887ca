"""Benchmark: total wall time of ``wavebed reproduce oda1995`` on this machine (target: under
5 minutes on 2 cores), beds and report included.

    python benchmarks/reproduce_wall_time.py            # the full reproduction
    python benchmarks/reproduce_wall_time.py --short    # the quick variant
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from wavebed.studies.reproduce import Settings, reproduce


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--short", action="store_true", help="the quick variant")
    parser.add_argument("--workers", type=int)
    args = parser.parse_args()
    settings = Settings.quick() if args.short else Settings()
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        reproduce(Path(folder) / "oda1995", settings=settings, workers=args.workers)
        seconds = time.perf_counter() - start
    label = "quick reproduction" if args.short else "full reproduction (21 runs, one period each)"
    print(f"{'benchmark':45s} {'wall [s]':>9s} {'target [s]':>10s} {'ratio':>6s}")
    print(f"{label:45s} {seconds:9.1f} {300.0:10.0f} {seconds / 300.0:6.2f}")


if __name__ == "__main__":
    main()
