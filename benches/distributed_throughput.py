"""Panoramas per second of ``parse3d.distributed`` on Ray and Dask with 1 and 2 workers, against the
single-process ``parse3d layout`` CLI with the same worker counts, in one run on the same inputs.

    .venv/bin/python benches/distributed_throughput.py [--count 60] [--cli target/release/parse3d]

Inputs are 1024x512 synthetic panoramas (``parse3d.synth.room``), as users' panoramas are; each engine starts
(its cluster, its actors or workers, their models) inside the timing, as a user's batch does. Prints a Markdown
table for BENCHMARKS.md.
"""

import argparse
import pathlib
import shutil
import subprocess
import tempfile
import time

import parse3d
from parse3d import distributed


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=60)
    ap.add_argument("--cli", default=str(pathlib.Path(__file__).resolve().parents[1] / "target/release/parse3d"))
    args = ap.parse_args()
    import ray

    tmp = pathlib.Path(tempfile.mkdtemp(prefix="parse3d-dist-"))
    paths = []
    for seed in range(args.count):
        path = tmp / "in" / f"room_{seed:03d}.png"
        path.parent.mkdir(exist_ok=True)
        parse3d.io.write_image(path, parse3d.synth.room(seed, max_tilt_deg=5.0)["image"])
        paths.append(path)
    rows = []
    for workers in (1, 2):
        runs = {}
        start = time.perf_counter()
        subprocess.run([args.cli, "layout", *map(str, paths), "-o", str(tmp / f"cli{workers}"), "--workers",
                        str(workers)], check=True, capture_output=True)
        runs["CLI (one process)"] = time.perf_counter() - start
        start = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False)
        distributed.layout_ray(paths, tmp / f"ray{workers}", workers=workers, threads_per_worker=2 // workers)
        ray.shutdown()
        runs["Ray Data"] = time.perf_counter() - start
        start = time.perf_counter()
        distributed.layout_dask(paths, tmp / f"dask{workers}", workers=workers, threads_per_worker=2 // workers)
        runs["Dask"] = time.perf_counter() - start
        cli = runs["CLI (one process)"]
        for engine, seconds in runs.items():
            rows.append((engine, workers, args.count / seconds, seconds / cli - 1.0))
    print("| engine | workers | panoramas/s | overhead vs the CLI |")
    print("|---|---|---|---|")
    for engine, workers, rate, overhead in rows:
        print(f"| {engine} | {workers} | {rate:.2f} | {100 * overhead:+.0f} % |")
    shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
