"""3D-PRNN training data: sequences from furniture parts and the encoder's depth input (numpy only, no torch)."""

import numpy as np
import pytest

from parse3d_train.prnn import data

EYE = np.eye(3).tolist()


def _part(centre, size, rotation=EYE):
    return {"centre": list(centre), "size": list(size), "rotation": rotation}


def test_mirrored_parts_keep_one_side_sorted_by_height():
    parts = [
        _part([0.0, 0.0, 1.0], [1.0, 1.0, 0.1]),  # top, centred
        _part([-0.4, 0.0, 0.5], [0.1, 0.1, 0.9]),  # left leg
        _part([0.4, 0.0, 0.5], [0.1, 0.1, 0.9]),  # right leg (mirror of the left)
    ]
    prims = data.shape_primitives(parts)
    assert len(prims) == 2
    leg, top = prims
    assert leg["sym"] and not top["sym"]
    assert leg["centre"][0] > 0  # the x >= 0 copy is kept
    assert leg["centre"][2] < top["centre"][2]
    seq = data.raw_sequence(prims)
    assert seq.shape == (6, data.STEP_VALUES)
    assert seq[:, 5].tolist() == [0, 0, 0, 0, 0, 1]
    # Sizes are in the unit frame (longest side 1): the top spans it along x.
    np.testing.assert_allclose(seq[3, 0], 1.0 / 1.0, atol=1e-6)
    boxes = data.boxes_of(prims)
    assert len(boxes) == 3


def test_rotation_axis_and_angle_round_trip():
    for axis in range(3):
        axis_out, angle = data.rotation_axis_angle(data.axis_rotation(axis, -0.3))
        assert axis_out == axis and angle == pytest.approx(-0.3)
    assert data.rotation_axis_angle(np.eye(3)) == (0, 0.0)


def test_depth_input_is_cropped_and_normalised():
    boxes = [(np.zeros(3), np.array([0.5, 0.3, 0.8]), np.eye(3))]
    d = data.render_depth(boxes, 0.2, 0.1)
    assert (d > 0).any() and (d == 0).any()
    x = data.normalise_depth(d)
    assert x.shape == (64, 64)
    fg = x[x > 0]
    assert fg.max() == pytest.approx(1.0) and fg.min() == pytest.approx(0.2, abs=1e-5)
    with pytest.raises(ValueError, match="no foreground"):
        data.normalise_depth(np.zeros((8, 8), np.float32))


def test_standardise_uses_per_axis_statistics():
    seqs = [data.raw_sequence([{"size": np.array([0.2, 0.4, 0.6]), "centre": np.array([0.1, 0.0, -0.1]),
                                "axis": 0, "angle": 0.0, "sym": False}]),
            data.raw_sequence([{"size": np.array([0.4, 0.8, 1.0]), "centre": np.array([0.3, 0.2, 0.1]),
                                "axis": 0, "angle": 0.0, "sym": False}])]
    norm = data.norm_of(seqs)
    np.testing.assert_allclose(norm["size_mean"], [0.3, 0.6, 0.8], atol=1e-6)
    z = data.standardise(seqs[0], norm)
    np.testing.assert_allclose(z[:, 0], [-1, -1, -1], atol=1e-4)


def test_parser_sequences_use_the_parts_frame_and_a_looser_mirror(tmp_path):
    parts = [
        _part([0.0, 0.0, 1.0], [1.0, 1.0, 0.1]),
        _part([-0.4, 0.0, 0.5], [0.1, 0.1, 0.9]),
        _part([0.4, 0.0, 0.5], [0.1, 0.1, 0.9]),
    ]
    # The parser's cuboids: a little off the parts, legs mirrored across a plane 0.01 off x = 0.
    parsed = [
        _part([0.0, 0.0, 0.99], [0.95, 0.97, 0.12]),
        _part([-0.39, 0.0, 0.5], [0.11, 0.1, 0.9]),
        _part([0.41, 0.0, 0.5], [0.11, 0.1, 0.9]),
    ]
    prims = data.shape_primitives(parsed, frame=parts, mirror_tol=data.PARSED_MIRROR_TOL)
    assert len(prims) == 2 and prims[0]["sym"]
    # In the parts' unit frame (longest side 1.0 = the top's width), not the parse's own.
    np.testing.assert_allclose(prims[1]["size"][0], 0.95, atol=1e-6)
    assert len(data.shape_primitives(parsed)) == 3  # the parts' exact tolerance pairs nothing
    import json

    (tmp_path / "m.parts.json").write_text(json.dumps({"parts": parts}))
    with pytest.raises(FileNotFoundError, match="parsed.json"):
        data.build(str(tmp_path), sequences="parser")
    (tmp_path / "m.parsed.json").write_text(json.dumps({"parts": parsed}))
    d = data.build(str(tmp_path), sequences="parser")
    assert len(d["seqs"]) == 1 and d["seqs"][0].shape == (6, data.STEP_VALUES)
    assert d["depths"].shape == (data.VIEWS, 64, 64)
    with pytest.raises(ValueError, match="sequences"):
        data.build(str(tmp_path), sequences="mesh")


def _corners(centre, size, rotation):
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    pts = np.asarray(centre) + (signs * np.asarray(size) / 2) @ np.asarray(rotation).T
    return np.array(sorted(map(tuple, np.round(pts, 6))))


def test_canonical_box_is_the_same_box_with_the_smallest_rotation():
    from parse3d_train.prnn.parsed import canonical_box

    c, s = [0.1, -0.2, 0.3], [0.4, 0.1, 0.7]
    quarter = data.axis_rotation(2, np.pi / 2)
    cc, ss, rr = canonical_box(c, s, quarter)
    assert np.allclose(rr, np.eye(3)) and np.allclose(ss, [0.1, 0.4, 0.7])
    assert np.allclose(_corners(c, s, quarter), _corners(cc, ss, rr))
    # A residual turn of half a degree about x snaps to the axes; 30 degrees about z is kept.
    _, _, rr = canonical_box(c, s, data.axis_rotation(0, np.radians(0.5)))
    assert np.allclose(rr, np.eye(3))
    turned = data.axis_rotation(2, np.radians(30)) @ data.axis_rotation(0, np.pi / 2)
    cc, ss, rr = canonical_box(c, s, turned)
    assert data.rotation_axis_angle(np.array(rr)) == pytest.approx((2, np.radians(30)))
    assert np.allclose(_corners(c, s, turned), _corners(cc, ss, rr))
    assert np.isclose(np.linalg.det(rr), 1.0)
