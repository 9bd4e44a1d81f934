"""``parse3d.distributed`` on local Ray and Dask clusters: 20 panoramas, every output compared with the
single-process ``parse3d layout`` CLI's (JSON byte for byte; ``align.json`` without its stage timings, which no two
runs share), and the summary table; three RGB-D scene folders likewise against ``parse3d scene`` (``scene.json``
without its stage timings). Skipped when the extras are not installed, failed under ``CI=true``."""

import json
import os
import pathlib
import subprocess

import pytest

import parse3d
from parse3d import distributed

ROOT = pathlib.Path(__file__).resolve().parents[2]
N = 20


def _need(module):
    try:
        return __import__(module)
    except ImportError:
        if os.environ.get("CI") == "true":
            raise
        pytest.skip(f"{module} is not installed (pip install 'parse3d[ray,dask]')")


def _cli():
    """The most recently built ``parse3d`` binary of this checkout."""
    built = [e for e in (ROOT / "target" / p / "parse3d" for p in ("release", "debug")) if e.exists()]
    if built:
        return max(built, key=lambda e: e.stat().st_mtime)
    if os.environ.get("CI") == "true":
        raise AssertionError("CI=true but no parse3d binary in target/ (cargo build -p parse3d-cli)")
    pytest.skip("no parse3d binary in target/ (cargo build -p parse3d-cli)")


@pytest.fixture(scope="module")
def panoramas(tmp_path_factory):
    """20 small synthetic panoramas, two with the same stem in another folder, and one file that is no image."""
    root = tmp_path_factory.mktemp("panos")
    paths = []
    for seed in range(N - 1):
        room = parse3d.synth.room(seed, width=256, furniture=2, max_tilt_deg=5.0)
        path = root / f"room_{seed:02d}.png"
        parse3d.io.write_image(path, room["image"])
        paths.append(path)
    (root / "again").mkdir()
    twin = root / "again" / "room_00.png"
    twin.write_bytes(paths[0].read_bytes())
    bad = root / "broken.png"
    bad.write_bytes(b"not an image")
    return paths + [twin, bad]


@pytest.fixture(scope="module")
def cli_outputs(panoramas, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    res = subprocess.run([str(_cli()), "layout", *map(str, panoramas), "-o", str(out)], capture_output=True,
                         text=True)
    assert res.returncode == 3, res.stderr  # the broken file fails, the others are done
    return out


def _files(folder):
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())


def _assert_same_outputs(got, want, panoramas):
    names = sorted(p.name for p in want.iterdir() if p.is_dir())
    assert names == sorted(p.name for p in got.iterdir() if p.is_dir() and not p.name.startswith("."))
    assert len(names) == len(panoramas) - 1 and "room_00-2" in names
    for name in names:
        assert _files(got / name) == _files(want / name), name
        for rel in _files(want / name):
            a, b = (got / name / rel).read_bytes(), (want / name / rel).read_bytes()
            if rel.name == "align.json":
                a, b = (json.loads(x) for x in (a, b))
                a.pop("timings_s"), b.pop("timings_s")
            assert a == b, f"{name}/{rel} differs from the CLI's"


def _assert_summary(df, out, panoramas):
    assert list(df.columns) == list(distributed.SUMMARY_COLUMNS)
    assert list(df["input"]) == [str(p) for p in panoramas]
    assert (out / "summary.parquet").exists()
    bad = df[df["input"].str.endswith("broken.png")]
    assert list(bad["status"]) == ["error"] and "broken.png" in bad["error"].iloc[0]
    ok = df[df["status"] == "ok"]
    assert len(ok) == len(panoramas) - 1
    assert (ok["walls"] >= 4).all() and (ok["floor_area_m2"] > 0).all() and (ok["seconds"] > 0).all()
    level = json.loads((out / "room_03" / "layout_level.json").read_text())
    assert ok[ok["input"].str.endswith("room_03.png")]["walls"].iloc[0] == len(level["uv"]) // 2


def test_ray_matches_the_cli(panoramas, cli_outputs, tmp_path):
    ray = _need("ray")
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True)
    try:
        df = distributed.layout_ray(panoramas, tmp_path, workers=2)
    finally:
        ray.shutdown()
    _assert_same_outputs(tmp_path, cli_outputs, panoramas)
    _assert_summary(df, tmp_path, panoramas)
    assert df["worker"].nunique() <= 2


def test_dask_matches_the_cli(panoramas, cli_outputs, tmp_path):
    _need("distributed")
    df = distributed.layout_dask(panoramas, tmp_path, workers=2)
    _assert_same_outputs(tmp_path, cli_outputs, panoramas)
    _assert_summary(df, tmp_path, panoramas)
    assert df["worker"].nunique() <= 2


SCENES = 3


@pytest.fixture(scope="module")
def scene_folders(tmp_path_factory):
    """Three synthetic RGB-D scene folders (``color.png``, ``depth.png``, ``camera.json``, instance masks)."""
    root = tmp_path_factory.mktemp("scenes")
    for seed in range(SCENES):
        subprocess.run([str(_cli()), "synth-scene", "--seed", str(seed), "-o", str(root / f"scene_{seed}")],
                       check=True, capture_output=True)
    return sorted(p for p in root.iterdir() if p.is_dir())


@pytest.fixture(scope="module")
def scene_cli_outputs(scene_folders, tmp_path_factory):
    out = tmp_path_factory.mktemp("scene_cli")
    res = subprocess.run([str(_cli()), "scene", str(scene_folders[0].parent), "--regions", "instances", "-o",
                          str(out)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return out


def _assert_same_scenes(got, want, frames, df):
    names = sorted(f.name for f in frames)
    assert names == sorted(p.name for p in want.iterdir() if p.is_dir())
    assert names == sorted(p.name for p in got.iterdir() if p.is_dir() and not p.name.startswith("."))
    for name in names:
        assert _files(got / name) == _files(want / name), name
        for rel in _files(want / name):
            a, b = (got / name / rel).read_bytes(), (want / name / rel).read_bytes()
            if rel.name == "scene.json":
                a, b = (json.loads(x) for x in (a, b))
                a.pop("seconds"), b.pop("seconds")
            assert a == b, f"{name}/{rel} differs from the CLI's"
    assert list(df.columns) == list(distributed.SCENE_SUMMARY_COLUMNS)
    assert list(df["input"]) == [str(f) for f in frames]
    assert (df["status"] == "ok").all() and (got / "summary.parquet").exists()
    for _, row in df.iterrows():
        scene = json.loads((pathlib.Path(row["output"]) / "scene.json").read_text())
        assert row["objects"] == len(scene["objects"]) and row["objects"] > 0
        assert row["classes"].split(",") == [o["class"] for o in scene["objects"]]
        assert 0.0 < row["explained_fraction"] <= 1.0


def test_scene_ray_matches_the_cli(scene_folders, scene_cli_outputs, tmp_path):
    ray = _need("ray")
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True)
    try:
        df = distributed.scene_ray(scene_folders, tmp_path, workers=2, regions="instances")
    finally:
        ray.shutdown()
    _assert_same_scenes(tmp_path, scene_cli_outputs, scene_folders, df)


def test_scene_dask_matches_the_cli(scene_folders, scene_cli_outputs, tmp_path):
    _need("distributed")
    df = distributed.scene_dask(scene_folders, tmp_path, workers=2, regions="instances")
    _assert_same_scenes(tmp_path, scene_cli_outputs, scene_folders, df)


def test_bad_arguments_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="at least one panorama"):
        distributed.layout_dask([], tmp_path)
    with pytest.raises(ValueError, match="at least one scene folder"):
        distributed.scene_dask([], tmp_path)
    with pytest.raises(ValueError, match="expected a scene folder"):
        distributed.scene_ray([tmp_path], tmp_path / "out")
    with pytest.raises(ValueError, match="regions"):
        distributed._scene_kwargs("auto", "mm", None, "any", "z")
    with pytest.raises(ValueError, match="threads_per_worker"):
        distributed._threads(2, 1, 0)


def test_predict_releases_the_gil_so_python_threads_overlap():
    """While one thread is inside ``predict`` (alignment, network and fit), another keeps running Python: with the
    GIL held it could not step at all until the call returned."""
    import threading

    model = parse3d.LayoutModel(threads=1)
    image = parse3d.io.read_image(ROOT / "assets" / "samples" / "room.png")
    model.predict(image)  # warm up: the first call loads the session's kernels
    inside = threading.Event()
    done = threading.Event()

    def work():
        inside.set()
        for _ in range(3):
            model.predict(image)
        done.set()

    def spin(until):
        steps = 0
        while not until():
            steps += 1
        return steps

    import time

    start = time.perf_counter()
    alone = spin(lambda: time.perf_counter() - start > 0.2) / 0.2  # steps per second with the GIL to itself
    worker = threading.Thread(target=work)
    worker.start()
    inside.wait()
    start = time.perf_counter()
    steps = spin(done.is_set)
    elapsed = time.perf_counter() - start
    worker.join()
    # With the GIL held inside predict, this thread could only step in the moments between the three calls
    # (a few percent of the time); released, it keeps most of its own pace on a core of its own.
    assert steps > 0.2 * alone * elapsed, (steps, alone, elapsed)
