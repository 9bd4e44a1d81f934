"""Tests of parse3d.LayoutModel on the committed ONNX fixtures (crates/parse3d-infer/tests/fixtures)."""

import inspect
import json
import os
import pathlib

import numpy as np
import pytest

import parse3d

FIXTURES = pathlib.Path(__file__).resolve().parents[2] / "crates" / "parse3d-infer" / "tests" / "fixtures"


def _runtime_available() -> bool:
    if os.environ.get("ORT_DYLIB_PATH") or os.environ.get("PARSE3D_ORT_LIB"):
        return True
    try:
        import onnxruntime  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture(autouse=True, scope="module")
def _ort_path():
    if not os.environ.get("ORT_DYLIB_PATH"):
        try:
            import glob

            import onnxruntime

            libs = sorted(glob.glob(os.path.join(os.path.dirname(onnxruntime.__file__), "capi", "libonnxruntime.so*")))
            if libs:
                os.environ["ORT_DYLIB_PATH"] = os.path.abspath(libs[-1])
        except ImportError:
            pass
    if not _runtime_available():
        pytest.skip("ONNX Runtime not installed (pip install 'onnxruntime>=1.31')")


def known_input(channels, height, width):
    c = np.arange(channels).reshape(-1, 1, 1)
    h = np.arange(height).reshape(1, -1, 1)
    w = np.arange(width).reshape(1, 1, -1)
    return (((7 * c + 3 * h + 5 * w) % 256) / 255.0).astype(np.float32)


def test_predict_raw_matches_onnxruntime():
    ort = pytest.importorskip("onnxruntime")
    path = FIXTURES / "layout1d.onnx"
    model = parse3d.LayoutModel(str(path), threads=1)
    assert model.contract == "layout-1d"
    assert model.input_shape == (1, 3, 512, 1024)
    # A 512x1024 float image in [0, 1]: no resize happens, so the outputs equal onnxruntime's.
    chw = known_input(3, 512, 1024)
    image = np.ascontiguousarray(np.transpose(chw, (1, 2, 0)))
    out = model.predict_raw(image)
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    bon, cor = sess.run(["boundary", "corner"], {"image": chw[None]})
    np.testing.assert_allclose(out["boundary"], bon, atol=1e-5)
    np.testing.assert_allclose(out["corner"], 1.0 / (1.0 + np.exp(-cor)), atol=1e-5)


def test_foreign_export_with_flags():
    model = parse3d.LayoutModel(str(FIXTURES / "horizonnet_export.onnx"), contract="layout-1d")
    out = model.predict_raw(np.full((256, 512, 3), 128, np.uint8), flip_tta=True)
    assert out["boundary"].shape == (1, 2, 1024)
    assert out["corner"].shape == (1, 1, 1024)
    assert np.all((out["corner"] >= 0) & (out["corner"] <= 1))


def test_contract_mismatch_is_value_error():
    with pytest.raises(ValueError, match=r"expected shape \[1, 3, 512, 1024\].*found \[1, 3, 256, 512\]"):
        parse3d.LayoutModel(str(FIXTURES / "wrong_shape.onnx"))
    with pytest.raises(ValueError, match="unknown model contract"):
        parse3d.LayoutModel(str(FIXTURES / "layout1d.onnx"), contract="layout-3d")


def test_bad_files_are_os_errors(tmp_path):
    with pytest.raises(OSError):
        parse3d.LayoutModel(str(tmp_path / "missing.onnx"))
    bad = tmp_path / "bad.onnx"
    bad.write_bytes((FIXTURES / "layout1d.onnx").read_bytes()[:100])
    with pytest.raises(OSError, match="not a loadable ONNX model"):
        parse3d.LayoutModel(str(bad))


def test_bad_images_are_value_errors():
    model = parse3d.LayoutModel(str(FIXTURES / "layout1d.onnx"))
    with pytest.raises(ValueError):
        model.predict_raw(np.zeros((10, 20), np.uint8))
    with pytest.raises(ValueError):
        model.predict_raw(np.full((8, 16, 3), np.nan, np.float32))
    with pytest.raises(ValueError, match="width = 2 x height"):
        model.predict(np.zeros((480, 640, 3), np.uint8))


REPO = pathlib.Path(__file__).resolve().parents[2]
SAMPLE = REPO / "assets" / "samples" / "room.png"


def test_bundled_model_is_embedded_and_predict_returns_a_layout_with_its_frames():
    model = parse3d.LayoutModel()
    assert model.contract == "layout-1d"
    assert model.input_shape == (1, 3, 512, 1024)
    room = model.predict(str(SAMPLE))
    assert isinstance(room, parse3d.layout.Layout)
    assert room.pano_hw == (512, 1024) and room.image.shape == (512, 1024, 3)
    doc = json.loads(room.to_json())
    assert len(doc["uv"]) >= 8 and len(doc["uv"]) % 2 == 0
    assert doc["z0"] > 0 > doc["z1"]
    # aligned_from_level is a pure yaw, and the rotations compose.
    a, l, al = room.aligned_from_input, room.level_from_input, room.aligned_from_level
    np.testing.assert_allclose(al @ l, a, atol=1e-9)
    np.testing.assert_allclose(al[2], [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(al[:, 2], [0, 0, 1], atol=1e-9)
    # The level room is the aligned one turned back by that yaw: p_level = al^T p_aligned.
    level = room.level
    assert isinstance(level, parse3d.layout.Layout) and level.pano_hw == (512, 1024) and level.image is None
    np.testing.assert_allclose(level.floor_xy_m, room.floor_xy_m @ al[:2, :2], atol=1e-9)
    assert level.wall_count == room.wall_count and level.ceiling_z_m == room.ceiling_z_m
    # The sample's label is in the level frame: evaluate scores a prediction there by default.
    label = REPO / "assets" / "samples" / "room_label_cor.txt"
    in_level = layout_iou3d(room, label)
    in_aligned = layout_iou3d(room, label, gt_frame="aligned")
    assert in_level >= 90.0, (in_level, in_aligned)
    assert in_aligned < in_level - 5.0, (in_level, in_aligned)
    assert layout_iou3d(room.level, label) == pytest.approx(in_level)


def layout_iou3d(pred, gt, **kwargs):
    return parse3d.layout.evaluate(pred, gt, **kwargs)["iou3d"]


def test_predict_takes_an_array_like_a_path_and_save_glb_textures_with_the_panorama(tmp_path):
    model = parse3d.LayoutModel(align=False)
    image = parse3d.io.read_image(SAMPLE)
    room = model.predict(image)
    assert room.to_json() == model.predict(str(SAMPLE)).to_json()
    np.testing.assert_array_equal(room.image, image)
    # Without alignment every frame is the input's.
    np.testing.assert_array_equal(room.aligned_from_input, np.eye(3))
    np.testing.assert_array_equal(room.level.floor_xy_m, room.floor_xy_m)
    room.save_glb(tmp_path / "textured.glb")
    room.level.save_glb(tmp_path / "plain.glb")
    textured, plain = (tmp_path / "textured.glb").stat().st_size, (tmp_path / "plain.glb").stat().st_size
    assert textured > plain + 10_000, (textured, plain)


def test_camera_height_is_a_deprecated_alias_of_camera_height_m():
    path = str(FIXTURES / "horizonnet_export.onnx")
    with pytest.warns(DeprecationWarning, match="'camera_height' is deprecated, use 'camera_height_m'"):
        model = parse3d.LayoutModel(path, contract="layout-1d", camera_height=2.0)
    assert isinstance(model, parse3d._native.infer.LayoutModel) and model.contract == "layout-1d"
    with pytest.raises(TypeError, match="both"):
        parse3d.LayoutModel(path, camera_height=2.0, camera_height_m=2.0)
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="camera_height_m"):
        parse3d.LayoutModel(path, contract="layout-1d", camera_height=-1.0)
    assert inspect.signature(parse3d.LayoutModel) == inspect.signature(parse3d._native.infer.LayoutModel)


def test_predict_to_folder_writes_the_cli_files(tmp_path):
    model = parse3d.LayoutModel(camera_height_m=2.0)
    room = model.predict_to_folder(str(SAMPLE), tmp_path / "room", save_raw=True)
    assert room.to_json() == model.predict(str(SAMPLE)).to_json()
    for name in ("aligned.png", "align.json", "layout.json", "layout_level.json", "layout.glb", "overlay.png"):
        assert (tmp_path / "room" / name).is_file(), name
    assert any((tmp_path / "room").rglob("*.npy"))
    assert json.loads((tmp_path / "room" / "layout.json").read_text()) == json.loads(room.to_json())
    level = json.loads((tmp_path / "room" / "layout_level.json").read_text())
    assert level == json.loads(room.level.to_json())
    assert room.camera_height_m == 2.0
    align = json.loads((tmp_path / "room" / "align.json").read_text())
    assert align["input"] == str(SAMPLE)
    np.testing.assert_allclose(align["aligned_from_input"], room.aligned_from_input, atol=1e-12)
    with pytest.raises(OSError):
        model.predict_to_folder(str(SAMPLE), tmp_path / "room" / "layout.json" / "below")


def test_a_missing_runtime_names_the_package_to_install(tmp_path):
    import subprocess
    import sys

    env = dict(os.environ, ORT_DYLIB_PATH=str(tmp_path / "libonnxruntime.so"))
    code = "import parse3d\ntry:\n    parse3d.LayoutModel()\nexcept OSError as e:\n    print(e)\n"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert 'pip install "onnxruntime>=1.31"' in out and "ORT_DYLIB_PATH" in out, out
