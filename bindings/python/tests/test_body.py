"""test_body.py: bodies through the Python package: shapes, posing, posmaps, NaN and size errors."""
import numpy as np
import pytest

import skirt


def test_procedural_body_counts(body):
    assert body.num_joints == 24 and body.num_vertices > 1000 and body.num_faces > 1000
    with skirt.Body.procedural(height=1.5, target_vertices=3000) as small:
        assert small.num_vertices < body.num_vertices


def test_pose_shapes_and_translation(ctx, body):
    rest = body.pose(ctx, np.zeros(72))
    assert rest.shape == (1, body.num_vertices, 3) and rest.dtype == np.float32
    poses = np.zeros((2, 24, 3), np.float32)
    poses[1, 18, 2] = 1.0  # bend an elbow in frame 1
    trans = np.array([[0, 0, 0], [0.5, 0, 0]], np.float32)
    v = body.pose(ctx, poses, trans)
    assert v.shape == (2, body.num_vertices, 3)
    np.testing.assert_allclose(v[0], rest[0], atol=1e-5)
    moved = v[1] - rest[0]
    assert np.abs(moved).max() > 0.4  # the translation (and the elbow) moved it
    assert np.median(moved[:, 0]) == pytest.approx(0.5, abs=1e-3)


def test_nan_pose_raises_invalid_value(ctx, body):
    p = np.zeros(72, np.float32)
    p[5] = np.nan
    with pytest.raises(skirt.SkirtError) as e:
        body.pose(ctx, p)
    assert e.value.status == skirt.Status.INVALID_VALUE and "NaN" in e.value.message
    with pytest.raises(skirt.SkirtError) as e:
        body.pose(ctx, np.zeros(72), trans=[np.inf, 0, 0])
    assert e.value.status == skirt.Status.INVALID_VALUE
    with pytest.raises(skirt.SkirtError) as e:
        body.posmap(ctx, p, resolution=32)
    assert e.value.status == skirt.Status.INVALID_VALUE


def test_wrong_pose_sizes_raise(ctx, body):
    with pytest.raises(skirt.SkirtError) as e:
        body.pose(ctx, np.zeros(70))
    assert e.value.status == skirt.Status.INVALID_SIZE
    with pytest.raises(skirt.SkirtError) as e:
        body.pose(ctx, np.zeros(72), trans=np.zeros(6))
    assert e.value.status == skirt.Status.INVALID_SIZE


def test_posmap(ctx, body):
    pm = body.posmap(ctx, np.zeros(72), resolution=32)
    assert pm.shape == (32, 32, 3)
    filled = np.abs(pm).sum(axis=2) > 0
    assert 0.1 < filled.mean() < 1.0  # UV charts with background
    with pytest.raises(skirt.SkirtError) as e:
        body.posmap(ctx, np.zeros(72), resolution=4)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT


def test_load_npz_errors(tmp_path):
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Body.load_npz(tmp_path / "missing.npz")
    assert e.value.status == skirt.Status.IO
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file at all")
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Body.load_npz(bad)
    assert e.value.status == skirt.Status.FORMAT


def test_closed_body_raises(ctx):
    b = skirt.Body.procedural()
    b.close()
    with pytest.raises(skirt.SkirtError) as e:
        b.pose(ctx, np.zeros(72))
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
