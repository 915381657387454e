"""test_points.py: rendering, PLY files and pose sequences through the Python package."""
import numpy as np
import pytest

import skirt


@pytest.fixture(scope="module")
def cloud(ctx, body):
    v = body.pose(ctx, np.zeros(72))[0]
    n = v - v.mean(axis=0)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return v, n.astype(np.float32)


def test_render(cloud, tmp_path):
    v, n = cloud
    img = skirt.render(v, n, width=64, height=48)
    assert img.shape == (48, 64, 4) and img.dtype == np.uint8
    body_px = (img != img[0, 0]).any(axis=2)  # pixels unlike the background corner
    assert 0.05 < body_px.mean() < 0.9
    lit = skirt.render(v, n, width=64, height=48, lambert=True, yaw_degrees=90)
    assert not np.array_equal(img, lit)
    skirt.render(v, None, width=16, height=16)
    skirt.render_png(tmp_path / "a.png", v, n, width=32, height=32)
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(skirt.SkirtError) as e:
        skirt.render(v, n, width=2, height=2)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
    with pytest.raises(skirt.SkirtError) as e:
        skirt.render(np.zeros((0, 3)))
    assert e.value.status == skirt.Status.INVALID_SIZE
    with pytest.raises(skirt.SkirtError) as e:
        skirt.render(v, n[:-1])
    assert e.value.status == skirt.Status.INVALID_SIZE


def test_ply_roundtrip(cloud, tmp_path):
    v, n = cloud
    skirt.write_ply(tmp_path / "a.ply", v, n)
    p, q = skirt.read_ply(tmp_path / "a.ply")
    np.testing.assert_array_equal(p, v)
    np.testing.assert_allclose(q, n, atol=1e-6)
    skirt.write_ply(tmp_path / "b.ply", v[:10])
    p, q = skirt.read_ply(tmp_path / "b.ply")
    assert p.shape == (10, 3) and q is None
    (tmp_path / "bad.ply").write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n")
    with pytest.raises(skirt.SkirtError) as e:
        skirt.read_ply(tmp_path / "bad.ply")
    assert e.value.status == skirt.Status.FORMAT


def test_motion_npz(body, tmp_path):
    f = 6
    poses = np.random.default_rng(0).normal(0, 0.1, (f, 72)).astype(np.float32)
    trans = np.arange(f * 3, dtype=np.float32).reshape(f, 3)
    np.savez(tmp_path / "m.npz", poses=poses, trans=trans, frame_time=np.float32(1 / 30))
    p, t = skirt.load_motion(body, tmp_path / "m.npz")
    np.testing.assert_array_equal(p, poses)
    np.testing.assert_array_equal(t, trans)
    p2, t2 = skirt.load_motion(body, tmp_path / "m.npz", stride=2, max_frames=2)
    np.testing.assert_array_equal(p2, poses[[0, 2]])
    np.testing.assert_array_equal(t2, trans[[0, 2]])
    np.savez(tmp_path / "short.npz", poses=poses[:, :30], trans=trans, frame_time=np.float32(1 / 30))
    with pytest.raises(skirt.SkirtError):
        skirt.load_motion(body, tmp_path / "short.npz")
    with pytest.raises(skirt.SkirtError) as e:
        skirt.load_motion(body, tmp_path / "m.npz", stride=0)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
