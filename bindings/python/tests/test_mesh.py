"""test_mesh.py: meshes from oriented points (screened Poisson) through the Python package."""
import numpy as np
import pytest

import skirt


def _sphere(n=3000, r=0.3):
    i = np.arange(n) + 0.5
    y = 1 - 2 * i / n
    t = np.pi * (3 - np.sqrt(5)) * np.arange(n)
    rr = np.sqrt(1 - y * y)
    nrm = np.stack([rr * np.cos(t), y, rr * np.sin(t)], axis=1).astype(np.float32)
    return (r * nrm).astype(np.float32), nrm


def test_sphere_mesh(ctx, tmp_path):
    p, n = _sphere()
    m = skirt.Mesh.from_points(ctx, p, n, cell=0.02)
    v, f, vn = m.vertices, m.faces, m.normals
    assert v.shape[1] == 3 and f.shape[1] == 3 and len(f) > 100
    assert abs(np.linalg.norm(v, axis=1) - 0.3).max() < 0.01
    # Closed: every undirected edge in exactly two faces; outward: normals along the radius.
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert (counts == 2).all()
    assert ((vn * v).sum(axis=1) > 0).all()
    m.write(tmp_path / "s.obj")
    m.write(tmp_path / "s.ply")
    pts, nrm = skirt.read_ply(tmp_path / "s.ply")
    assert pts.shape == v.shape and nrm is not None
    assert (tmp_path / "s.obj").read_text().count("\nf ") == len(f)
    m.render_png(tmp_path / "s.png", width=64, height=64)
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mesh_bad_input(ctx):
    p, n = _sphere(100)
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Mesh.from_points(ctx, p[:3], n[:3])
    assert e.value.status == skirt.Status.INVALID_ARGUMENT and "at least 4 points" in e.value.message
    with pytest.raises(skirt.SkirtError):
        skirt.Mesh.from_points(ctx, p, None)
    bad = p.copy()
    bad[5, 0] = np.nan
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Mesh.from_points(ctx, bad, n)
    assert e.value.status == skirt.Status.INVALID_VALUE
