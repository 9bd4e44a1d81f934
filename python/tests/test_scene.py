"""Tests of parse3d.scene on a rendered room with one box: known answers of every stage, errors."""

import math
import pathlib

import numpy as np
import pytest

from parse3d import geometry, scene

FX = FY = 262.5
CX, CY = 159.5, 119.5
W, H = 320, 240


def quad(a, b, c, d):
    return [a, b, c, d], [[0, 1, 2], [0, 2, 3]]


def box(lo, hi):
    """A closed box, faces wound outward."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0], [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]]
    f = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]]
    return np.array(v, np.float32), np.array(f, np.int64)


def merged(parts):
    verts, faces, n = [], [], 0
    for v, f in parts:
        verts.append(np.asarray(v, np.float32))
        faces.append(np.asarray(f, np.int64) + n)
        n += len(v)
    return np.concatenate(verts), np.concatenate(faces)


def camera_pose(pitch_deg=20.0, height=1.4):
    s, c = math.sin(math.radians(pitch_deg)), math.cos(math.radians(pitch_deg))
    # Columns: camera x = +x, camera y (down), camera z (forward) pitched down, looking along +y.
    return np.array([[1, 0, 0, 0], [0, -s, c, 0], [0, -c, -s, height], [0, 0, 0, 1]], np.float64)


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    # A 6 x 6 x 2.6 m room around the camera (inward-facing quads) and a 0.8 x 0.6 x 0.9 m box on the floor.
    room = box([-3, -3, 0], [3, 3, 2.6])
    room = (room[0], room[1][:, ::-1].copy())
    obj = box([-0.4, 2.0, 0.0], [0.4, 2.6, 0.9])
    verts, faces = merged([room, obj])
    pose = camera_pose()
    depth = geometry.render_depth(verts, faces, FX, FY, CX, CY, (H, W), world_from_camera=pose)
    alone = geometry.render_depth(obj[0], obj[1], FX, FY, CX, CY, (H, W), world_from_camera=pose)
    regions = ((alone > 0) & (np.abs(alone - depth) < 1e-4)).astype(np.uint16) * 7
    lib = tmp_path_factory.mktemp("library")
    for cls, size in [("cabinet", (0.8, 0.6, 0.9)), ("cabinet", (0.4, 0.4, 1.8)), ("table", (1.4, 0.8, 0.75))]:
        v, f = box([-size[0] / 2, -size[1] / 2, 0], [size[0] / 2, size[1] / 2, size[2]])
        (lib / cls).mkdir(exist_ok=True)
        name = f"{cls}_{'x'.join(f'{s:g}' for s in size)}"
        with open(lib / cls / f"{name}.obj", "w") as out:
            out.writelines(f"v {a} {b} {c}\n" for a, b, c in v)
            out.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)
    camera = {"fx": FX, "fy": FY, "cx": CX, "cy": CY, "world_from_camera": pose}
    color = np.full((H, W, 3), 128, np.uint8)
    return {"depth": depth, "regions": regions, "library": str(lib), "camera": camera, "color": color, "obj": obj}


def test_parse_places_the_true_box(frame):
    out = scene.parse(frame["color"], frame["depth"], frame["camera"], regions=frame["regions"],
                      library=frame["library"], library_units="m")
    assert len(out["layout"]) == 6
    objects = out["objects"]
    assert len(objects) == 1, objects
    o = objects[0]
    assert o["class"] == "cabinet" and o["region"] == 7 and "0.8x0.6x0.9" in o["model"]
    m = np.array(o["world_from_model"])
    # The model's base centre (0, 0, 0) lands at the box's (0, 2.3, 0) within 3 cm.
    assert np.allclose(m[:3, 3], [0.0, 2.3, 0.0], atol=0.03), m
    assert out["depth"].shape == (H, W) and out["instances"].dtype == np.uint16
    valid = frame["depth"] > 0
    explained = np.abs(out["depth"][valid] - frame["depth"][valid]) <= 0.1 * frame["depth"][valid]
    assert explained.mean() > 0.95


REPO = pathlib.Path(__file__).resolve().parents[2]
CLASSIFIER = REPO / "assets" / "models" / "region-class.onnx"


def test_parse_with_the_bundled_region_classifier(frame):
    out = scene.parse(frame["color"], frame["depth"], frame["camera"], regions=frame["regions"],
                      library=frame["library"], library_units="m", model=CLASSIFIER)
    objects = out["objects"]
    assert len(objects) == 1, objects
    o = objects[0]
    # Eq. 4.4 scored the candidates: the classifier's probabilities are recorded, and the aligned model still
    # explains the box (the library holds only cabinets and a table, both among the classes it ranks).
    assert 0.0 <= o["p_class"] <= 1.0 and 0.0 <= o["p_background"] <= 1.0, o
    m = np.array(o["world_from_model"])
    assert np.allclose(m[:3, 3], [0.0, 2.3, 0.0], atol=0.05), m


def test_a_model_that_is_not_a_region_classifier_is_refused(frame, tmp_path):
    c, r = frame["camera"], frame["regions"]
    with pytest.raises(OSError):
        scene.parse(frame["color"], frame["depth"], c, regions=r, model=tmp_path / "missing.onnx")
    layout = REPO / "crates" / "parse3d-infer" / "tests" / "fixtures" / "layout1d.onnx"
    with pytest.raises(ValueError, match="region-class"):
        scene.parse(frame["color"], frame["depth"], c, regions=r, model=layout)


def test_stages_known_answers(frame):
    v, f = frame["obj"]
    truth = np.eye(4)
    cost = scene.fitting_cost(frame["depth"], frame["regions"], frame["camera"], v, f, truth)
    assert cost["total"] < 0.01, cost
    aside = np.eye(4)
    aside[0, 3] = 0.5
    worse = scene.fitting_cost(frame["depth"], frame["regions"], frame["camera"], v, f, aside)
    assert worse["total"] > cost["total"] + 0.1
    best = scene.align(frame["depth"], frame["regions"], frame["camera"], library=frame["library"],
                       library_units="m", keep=2)
    assert len(best) == 2 and best[0]["model_name"] == "cabinet_0.8x0.6x0.9"
    assert best[0]["cost"]["total"] <= best[1]["cost"]["total"]
    chosen = scene.compose(frame["depth"], frame["camera"], frame["regions"], [
        {"region": 7, "vertices": v, "faces": f, "world_from_model": aside},
        {"region": 7, "vertices": v, "faces": f, "world_from_model": truth},
    ])
    assert chosen["selected"] == [1]
    assert chosen["energy"]["total"] < chosen["start_energy"]["total"]


def test_bad_input_raises(frame):
    d, c, r = frame["depth"], frame["camera"], frame["regions"]
    with pytest.raises(ValueError, match="fx"):
        scene.parse(frame["color"], d, {"fy": FY, "cx": CX, "cy": CY}, regions=r)
    with pytest.raises(ValueError):
        scene.parse(frame["color"][:10], d, c, regions=r)
    with pytest.raises(ValueError, match="65535"):
        scene.parse(frame["color"], d, c, regions=r.astype(np.int32) * 10000)
    with pytest.raises(ValueError):
        scene.parse(frame["color"], d[:, :100], c, regions=r)
    with pytest.raises(OSError):
        scene.parse(frame["color"], d, c, regions=r, library="/nonexistent/library")
    with pytest.raises(ValueError, match="weights"):
        v, f = frame["obj"]
        scene.fitting_cost(d, r, c, v, f, np.eye(4), weights="heavy")
    with pytest.raises(ValueError, match="region 3"):
        v, f = frame["obj"]
        scene.compose(d, c, r, [{"region": 3, "vertices": v, "faces": f, "world_from_model": np.eye(4)}])
