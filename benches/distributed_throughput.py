"""Panoramas per second of ``parse3d.distributed`` on Ray and Dask with 1 and 2 workers, against the
single-process ``parse3d layout`` CLI with the same worker counts, in one run on the same inputs.

    .venv/bin/python benches/distributed_throughput.py [--count 60] [--cli target/release/parse3d]

Inputs are 1024x512 synthetic panoramas (``parse3d.synth.room``), as users' panoramas are. The cluster's start is
timed apart (a user's cluster is up already); the run's time includes starting the actors or worker models, as a
batch does. Prints a Markdown table for BENCHMARKS.md.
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
        threads = 2 // workers
        start = time.perf_counter()
        subprocess.run([args.cli, "layout", *map(str, paths), "-o", str(tmp / f"cli{workers}"), "--workers",
                        str(workers)], check=True, capture_output=True)
        cli = time.perf_counter() - start
        rows.append(("CLI (one process)", workers, 0.0, args.count / cli, 0.0))
        start = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False)
        up = time.perf_counter() - start
        start = time.perf_counter()
        distributed.layout_ray(paths, tmp / f"ray{workers}", workers=workers, threads_per_worker=threads)
        run = time.perf_counter() - start
        ray.shutdown()
        rows.append(("Ray Data", workers, up, args.count / run, run / cli - 1.0))
        from distributed import Client, LocalCluster

        start = time.perf_counter()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster)
        up = time.perf_counter() - start
        start = time.perf_counter()
        distributed.layout_dask(paths, tmp / f"dask{workers}", workers=workers, threads_per_worker=threads,
                                client=client)
        run = time.perf_counter() - start
        client.close()
        cluster.close()
        rows.append(("Dask", workers, up, args.count / run, run / cli - 1.0))
    print("| engine | workers | cluster start (s) | panoramas/s (models loaded in the run) | overhead vs the CLI |")
    print("|---|---|---|---|---|")
    for engine, workers, up, rate, overhead in rows:
        print(f"| {engine} | {workers} | {up:.1f} | {rate:.2f} | {100 * overhead:+.0f} % |")
    shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
