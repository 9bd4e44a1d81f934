"""Room layouts over many panoramas, and scenes over many RGB-D frames, on a Ray or Dask cluster, with parse3d's own
pipeline in every worker.

``layout_ray(paths, out_dir, ...)`` and ``layout_dask(paths, out_dir, ...)`` run what ``parse3d layout`` runs,
image by image; ``scene_ray(frames, out_dir, ...)`` and ``scene_dask(frames, out_dir, ...)`` run what
``parse3d scene`` runs on scene folders (``color.png``, ``depth.png``, ``camera.json``), frame by frame. They run on
an engine the caller already uses; parse3d brings no scheduler of its own:

- **Ray** (``pip install "parse3d[ray]"``): a Ray Data dataset of the input paths, ``map_batches`` with one actor per
  worker, each holding one ``parse3d.LayoutModel`` (the ONNX Runtime session is loaded once per actor).
- **Dask** (``pip install "parse3d[dask]"``): ``distributed.Client.map`` over chunks of the inputs; each worker
  process loads its model once and keeps it (a cached loader).

Each image's files land in ``out_dir/<name>/`` exactly as ``parse3d layout`` writes them (the same writer, the
same names: the stem, ``-2``, ``-3``... for repeated stems, each folder written whole or not at all). A summary
table, ``out_dir/summary.parquet``, has one row per input: ``input``, ``output``, ``status`` (``"ok"`` or
``"error"``), ``error``, ``seconds``, ``walls``, ``floor_area_m2``, ``room_height_m``, ``camera_height_m``,
``worker``. A failing image is a row with its error; the others go on. The scene helpers write each frame's folder
``out_dir/<folder name>/`` as ``parse3d scene`` does, and their table has ``objects``, ``classes`` and
``explained_fraction`` in place of the layout numbers (:data:`SCENE_SUMMARY_COLUMNS`).

Threads: each worker's ONNX Runtime intra-op threads and its rayon pool get ``threads_per_worker`` threads, by
default the cluster's CPUs divided by the workers, so that workers x threads never oversubscribes the cores.

Paths must be readable by every worker: local paths on one machine, or a shared file system (NFS, or object
storage mounted with s3fs/gcsfuse) on a cluster; ``docs/scaling.md`` shows both.
"""

import os
import pathlib
import socket
import time

__all__ = ["layout_ray", "layout_dask", "scene_ray", "scene_dask", "SUMMARY_COLUMNS", "SCENE_SUMMARY_COLUMNS"]

#: The columns of the summary table, in order.
SUMMARY_COLUMNS = (
    "input",
    "output",
    "status",
    "error",
    "seconds",
    "walls",
    "floor_area_m2",
    "room_height_m",
    "camera_height_m",
    "worker",
)

#: The columns of the scene helpers' summary table, in order.
SCENE_SUMMARY_COLUMNS = (
    "input",
    "output",
    "status",
    "error",
    "seconds",
    "objects",
    "classes",
    "explained_fraction",
    "worker",
)


def _plan(paths, out_dir):
    """One task per input: its path and its output folder, named as ``parse3d layout`` names them."""
    from ._native import infer

    paths = [os.fspath(p) for p in paths]
    if not paths:
        raise ValueError("paths: expected at least one panorama, got none")
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = infer.output_names(paths)
    return [{"input": p, "output": str(out_dir / n)} for p, n in zip(paths, names)]


def _plan_scenes(frames, out_dir):
    """One task per scene folder: its path and its output folder ``out_dir/<folder name>``."""
    frames = [os.fspath(f) for f in frames]
    if not frames:
        raise ValueError("frames: expected at least one scene folder, got none")
    names = [pathlib.Path(f).name for f in frames]
    seen = set()
    for f, n in zip(frames, names):
        if not (pathlib.Path(f) / "camera.json").is_file():
            raise ValueError(f"{f}: expected a scene folder (color.png, depth.png, camera.json)")
        if n in seen:
            raise ValueError(f"{f}: another scene folder is also named {n!r}; their outputs would collide")
        seen.add(n)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [{"input": f, "output": str(out_dir / n)} for f, n in zip(frames, names)]


def _threads(cpus, workers, threads_per_worker):
    """Threads per worker: the given count, else the CPUs shared out between the workers (at least 1)."""
    if threads_per_worker is not None:
        if threads_per_worker < 1:
            raise ValueError(f"threads_per_worker: expected at least 1, got {threads_per_worker}")
        return int(threads_per_worker)
    return max(1, int(cpus) // workers)


class _Worker:
    """One model and the loop over its tasks; what a Ray actor or a Dask worker holds."""

    columns = SUMMARY_COLUMNS

    def __init__(self, options, threads):
        # Before parse3d's first parallel call in this process, so rayon's pool takes this size.
        os.environ["RAYON_NUM_THREADS"] = str(threads)
        from .model import LayoutModel

        options = dict(options)
        self.save_raw = options.pop("save_raw")
        self.model = LayoutModel(threads=threads, **options)
        self.name = f"{socket.gethostname()}:{os.getpid()}"

    def work(self, task):
        """The layout numbers of one task's panorama, its folder written."""
        room = self.model.predict_to_folder(task["input"], task["output"], save_raw=self.save_raw)
        return {"walls": room.wall_count, "floor_area_m2": room.floor_area_m2, "room_height_m": room.room_height_m,
                "camera_height_m": room.camera_height_m}

    def run(self, task):
        """Runs one task into its folder; the summary row, with the error when it failed."""
        row = {c: None for c in self.columns}
        row.update(input=task["input"], output=task["output"], worker=self.name)
        start = time.perf_counter()
        try:
            numbers = self.work(task)
        except (ValueError, OSError) as e:
            row.update(status="error", error=str(e))
        else:
            row.update(status="ok", **numbers)
        row["seconds"] = time.perf_counter() - start
        return row


class _SceneWorker(_Worker):
    """The scene pipeline of ``parse3d scene`` and the loop over its tasks."""

    columns = SCENE_SUMMARY_COLUMNS

    def __init__(self, options, threads):
        os.environ["RAYON_NUM_THREADS"] = str(threads)
        self.options = dict(options)
        self.name = f"{socket.gethostname()}:{os.getpid()}"

    def work(self, task):
        """The counts of one task's scene, its folder written."""
        from . import scene

        d = pathlib.Path(task["input"])
        options = dict(self.options)
        regions = d / "instances.png" if options.pop("regions") == "instances" else None
        rec = scene.parse_to_folder(d / "color.png", d / "depth.png", d / "camera.json", task["output"],
                                    regions=regions, **options)
        return {"objects": rec["objects"], "classes": ",".join(rec["classes"]),
                "explained_fraction": rec["explained_fraction"]}


#: What each helper's workers run, by kind.
_WORKERS = {"layout": _Worker, "scene": _SceneWorker}


def _summary(rows, out_dir, kind="layout"):
    """The summary table in input order, also written atomically to ``out_dir/summary.parquet``."""
    import pandas as pd

    df = pd.DataFrame(rows, columns=list(_WORKERS[kind].columns))
    for col in ("walls", "objects"):
        if col in df:
            df[col] = df[col].astype("Int64")
    path = pathlib.Path(out_dir) / "summary.parquet"
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)
    return df


def _model_kwargs(model, align, camera_height_m, mode, save_raw):
    return {"path": None if model is None else os.fspath(model), "align": align,
            "camera_height_m": camera_height_m, "mode": mode, "save_raw": save_raw}


def _scene_kwargs(regions, depth_format, library, library_units, library_up):
    if regions not in (None, "instances"):
        raise ValueError(f"regions: expected None (automatic proposals) or 'instances', got {regions!r}")
    return {"regions": regions, "depth_format": depth_format,
            "library": None if library is None else os.fspath(library), "library_units": library_units,
            "library_up": library_up}


class _RayActor:
    """A Ray Data actor: one worker of ``kind`` for its lifetime, one batch of tasks per call."""

    def __init__(self, kind, options, threads):
        self.worker = _WORKERS[kind](options, threads)

    def __call__(self, batch):
        import pandas as pd

        rows = [self.worker.run(t) for t in batch.to_dict("records")]
        df = pd.DataFrame(rows, columns=list(self.worker.columns))
        return df.astype({c: "float64" for c in ("walls", "objects") if c in df})


def layout_ray(paths, out_dir, *, model=None, workers=None, threads_per_worker=None, address=None, align=True,
               camera_height_m=1.6, mode="auto", save_raw=False):
    """``parse3d layout`` over ``paths`` on Ray; returns the summary table (a pandas DataFrame, input order).

    ``address`` names a running cluster (``"auto"``, ``"ray://head:10001"``); without it an already initialised Ray
    is used, else a local one is started. ``workers`` defaults to the cluster's CPUs divided by
    ``threads_per_worker`` (1 thread each by default). Raises ImportError naming the extra when Ray is missing,
    ValueError for no paths or bad counts, OSError when ``out_dir`` cannot be created.
    """
    tasks = _plan(paths, out_dir)
    options = _model_kwargs(model, align, camera_height_m, mode, save_raw)
    return _run_ray("layout", tasks, options, out_dir, workers, threads_per_worker, address)


def scene_ray(frames, out_dir, *, workers=None, threads_per_worker=None, address=None, regions=None,
              depth_format="mm", library=None, library_units="any", library_up="z"):
    """``parse3d scene`` over the scene folders ``frames`` on Ray; returns the summary table (input order).

    Each frame's folder lands in ``out_dir/<folder name>/`` as ``parse3d scene`` writes it
    (:func:`parse3d.scene.parse_to_folder`). ``regions`` is ``None`` (automatic proposals) or ``"instances"`` (each
    folder's ``instances.png``); ``depth_format``, ``library``, ``library_units`` and ``library_up`` are those of
    ``parse3d scene``. ``address``, ``workers`` and ``threads_per_worker`` as in :func:`layout_ray`. Raises
    ImportError naming the extra when Ray is missing, ValueError for no frames, a folder that is not a scene folder
    or two with the same name.
    """
    tasks = _plan_scenes(frames, out_dir)
    options = _scene_kwargs(regions, depth_format, library, library_units, library_up)
    return _run_ray("scene", tasks, options, out_dir, workers, threads_per_worker, address)


def _run_ray(kind, tasks, options, out_dir, workers, threads_per_worker, address):
    try:
        import ray
    except ImportError as e:
        raise ImportError(f'{kind}_ray needs Ray: pip install "parse3d[ray]"') from e
    if address is not None:
        ray.init(address=address, ignore_reinit_error=True)
    elif not ray.is_initialized():
        ray.init()
    cpus = int(ray.cluster_resources().get("CPU", 1))
    workers, threads = _counts(cpus, workers, threads_per_worker, len(tasks))
    # Blocks made up front (no repartition task), so the actors may hold every CPU of the cluster.
    blocks = min(len(tasks), 4 * workers)
    ds = ray.data.from_items(tasks, override_num_blocks=blocks)
    results = ds.map_batches(
        _RayActor,
        fn_constructor_kwargs={"kind": kind, "options": options, "threads": threads},
        batch_format="pandas",
        batch_size=-(-len(tasks) // blocks),
        concurrency=workers,
        num_cpus=threads,
    )
    order = {t["input"]: i for i, t in enumerate(tasks)}
    rows = sorted(results.to_pandas().to_dict("records"), key=lambda r: order[r["input"]])
    return _summary(rows, out_dir, kind)


def _counts(cpus, workers, threads_per_worker, n_tasks):
    """(workers, threads per worker) for a cluster of ``cpus`` CPUs and ``n_tasks`` inputs."""
    if workers is not None and workers < 1:
        raise ValueError(f"workers: expected at least 1, got {workers}")
    if workers is None:
        workers = max(1, cpus // (threads_per_worker or 1))
    workers = min(workers, n_tasks)
    return workers, _threads(cpus, workers, threads_per_worker)


#: The ``_Worker`` of this process, by its settings (Dask's cached loader: one model per worker process).
_DASK_WORKERS = {}


def _dask_run(tasks, kind, options, threads):
    key = (kind, tuple(sorted(options.items())), threads)
    worker = _DASK_WORKERS.get(key)
    if worker is None:
        worker = _DASK_WORKERS[key] = _WORKERS[kind](options, threads)
    return [worker.run(t) for t in tasks]


def layout_dask(paths, out_dir, *, model=None, workers=None, threads_per_worker=None, client=None, address=None,
                align=True, camera_height_m=1.6, mode="auto", save_raw=False):
    """``parse3d layout`` over ``paths`` on Dask; returns the summary table (a pandas DataFrame, input order).

    ``client`` is a ``distributed.Client`` to use, ``address`` a scheduler to connect to (``"tcp://host:8786"``);
    with neither, a ``LocalCluster`` of ``workers`` single-threaded worker processes on loopback is started and
    closed afterwards. Each worker process loads the model once. Raises ImportError naming the extra when Dask is
    missing, ValueError for no paths or bad counts, OSError when ``out_dir`` cannot be created.
    """
    tasks = _plan(paths, out_dir)
    options = _model_kwargs(model, align, camera_height_m, mode, save_raw)
    return _run_dask("layout", tasks, options, out_dir, workers, threads_per_worker, client, address)


def scene_dask(frames, out_dir, *, workers=None, threads_per_worker=None, client=None, address=None, regions=None,
               depth_format="mm", library=None, library_units="any", library_up="z"):
    """``parse3d scene`` over the scene folders ``frames`` on Dask; returns the summary table (input order).

    The outputs and options of :func:`scene_ray`; ``client``, ``address`` and ``workers`` as in
    :func:`layout_dask`. Raises ImportError naming the extra when Dask is missing, ValueError for no frames, a folder
    that is not a scene folder or two with the same name.
    """
    tasks = _plan_scenes(frames, out_dir)
    options = _scene_kwargs(regions, depth_format, library, library_units, library_up)
    return _run_dask("scene", tasks, options, out_dir, workers, threads_per_worker, client, address)


def _run_dask(kind, tasks, options, out_dir, workers, threads_per_worker, client, address):
    try:
        from distributed import Client, LocalCluster
    except ImportError as e:
        raise ImportError(f'{kind}_dask needs Dask: pip install "parse3d[dask]"') from e
    own = None
    if client is None and address is not None:
        client = own = Client(address)
    if client is None:
        n = min(workers or os.cpu_count() or 1, len(tasks))
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = own = Client(cluster)
    try:
        info = client.scheduler_info()["workers"]
        cpus = sum(w.get("nthreads", 1) for w in info.values()) or 1
        workers, threads = _counts(cpus, workers or len(info) or 1, threads_per_worker, len(tasks))
        chunk = max(1, -(-len(tasks) // (4 * workers)))
        chunks = [tasks[i:i + chunk] for i in range(0, len(tasks), chunk)]
        futures = client.map(_dask_run, chunks, kind=kind, options=options, threads=threads, pure=False)
        rows = [row for part in client.gather(futures) for row in part]
    finally:
        if own is not None:
            cluster = own.cluster
            own.close()
            if cluster is not None:
                cluster.close()
    return _summary(rows, out_dir, kind)
