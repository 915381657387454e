"""test_avatar.py: training, animation, files, evaluation and metrics through the Python package."""
import numpy as np
import pytest

import skirt


def test_config_resolution(tiny):
    c = skirt.config(overrides=tiny)
    assert c["fine"]["epochs"] == 1 and c["fine"]["width"] == 32 and c["method"] == "skirt"
    assert skirt.config(method="pop")["base_points"] == "body"
    with pytest.raises(skirt.SkirtError) as e:
        skirt.config(overrides={"fine": {"epochz": 1}})
    assert e.value.status == skirt.Status.INVALID_ARGUMENT and "epochs" in e.value.message
    with pytest.raises(skirt.SkirtError):
        skirt.config(preset="huge")


def test_animate(ctx, avatar, body, dataset):
    n = avatar.num_points
    assert n > 100
    pose, trans = dataset.pose("test", 0)
    pts, nrm = avatar.animate(ctx, pose, body=body)
    assert pts.shape == (1, n, 3) and nrm.shape == (1, n, 3)
    assert np.isfinite(pts).all()
    assert 1.2 < pts[0, :, 1].max() - pts[0, :, 1].min() < 2.2  # a 1.7 m body, posed
    np.testing.assert_allclose(np.linalg.norm(nrm[0], axis=1), 1.0, atol=1e-3)
    # Two frames, the second translated; the avatar's own body gives the same result as the given body.
    two, _ = avatar.animate(ctx, np.stack([pose, pose]), trans=[[0, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(two[0], pts[0], atol=1e-4)
    np.testing.assert_allclose(two[1] - two[0], np.tile([0, 1, 0], (n, 1)), atol=1e-4)


def test_animate_errors(ctx, avatar, body):
    p = np.zeros(72, np.float32)
    p[40] = np.nan
    with pytest.raises(skirt.SkirtError) as e:
        avatar.animate(ctx, p, body=body)
    assert e.value.status == skirt.Status.INVALID_VALUE
    with pytest.raises(skirt.SkirtError) as e:
        avatar.animate(ctx, np.zeros(71), body=body)
    assert e.value.status == skirt.Status.INVALID_SIZE
    with pytest.raises(skirt.SkirtError) as e:
        avatar.animate_cl(ctx, np.zeros(72), 0, 0, body=body)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT


def test_animate_upsampled(ctx, avatar, body, dataset):
    n = avatar.num_points
    pose, _ = dataset.pose("test", 0)
    base, _ = avatar.animate(ctx, pose, body=body)
    frames = avatar.animate_upsampled(ctx, np.stack([pose, pose]), body=body, loops=2, samples=40)
    assert len(frames) == 2
    pts, nrm = frames[0]
    assert n < len(pts) <= n + 40 + 20 and nrm.shape == pts.shape
    np.testing.assert_array_equal(pts[:n], base[0])  # the avatar's own points first, unchanged
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-3)
    # Each new point lies near the predicted cloud.
    d = np.linalg.norm(pts[n:, None, :] - base[0][None, :, :], axis=2).min(axis=1)
    assert d.max() < 0.15
    up = avatar.evaluate(ctx, dataset, "test", body=body, upsample_loops=1)
    assert up.frames == 1 and 0 < up.cd < 0.05
    with pytest.raises(skirt.SkirtError) as e:
        avatar.animate_upsampled(ctx, pose, body=body, loops=9)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT


def test_save_load_roundtrip(ctx, avatar, body, tmp_path):
    path = tmp_path / "a.skirt"
    avatar.save(path)
    with skirt.Avatar.load(path) as b:
        assert b.num_points == avatar.num_points
        with b.body() as bb:
            assert bb.num_vertices == body.num_vertices
        pose = np.zeros(72, np.float32)
        pose[50] = 0.5
        np.testing.assert_allclose(b.animate(ctx, pose)[0], avatar.animate(ctx, pose, body=body)[0], atol=1e-5)


def test_damaged_and_newer_files(avatar, tmp_path):
    path = tmp_path / "a.skirt"
    avatar.save(path)
    raw = bytearray(path.read_bytes())
    damaged = tmp_path / "damaged.skirt"
    bad = bytearray(raw)
    bad[len(bad) // 2] ^= 0xFF
    damaged.write_bytes(bytes(bad))
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Avatar.load(damaged)
    assert e.value.status == skirt.Status.FORMAT
    newer = tmp_path / "newer.skirt"
    nv = bytearray(raw)
    nv[8:12] = (99).to_bytes(4, "little")
    newer.write_bytes(bytes(nv))
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Avatar.load(newer)
    assert e.value.status == skirt.Status.VERSION
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Avatar.load(tmp_path / "missing.skirt")
    assert e.value.status == skirt.Status.IO


def test_evaluate_and_metrics(ctx, avatar, dataset, body):
    m = avatar.evaluate(ctx, dataset, "test", body=body)
    assert m.frames == 1 and 0 < m.cd < 0.05 and m.nml > 0 and m.radius_mean > 0
    pts, nrm = dataset.scan("test", 0)
    same = skirt.metrics(ctx, pts, nrm, pts, nrm)
    assert same.cd == pytest.approx(0, abs=1e-9) and same.nml == pytest.approx(0, abs=1e-6)
    shifted = skirt.metrics(ctx, pts + [0, 0, 0.01], nrm, pts, nrm)
    assert shifted.cd > 1e-5
    with pytest.raises(skirt.SkirtError) as e:
        skirt.metrics(ctx, pts, nrm[:-1], pts, nrm)
    assert e.value.status == skirt.Status.INVALID_SIZE


def test_evaluate_regions(ctx, avatar, dataset, body):
    m = avatar.evaluate(ctx, dataset, "test", body=body)
    r = avatar.evaluate_regions(ctx, dataset, "test", body=body)
    assert set(r.regions) == {"torso", "arms", "upper_legs", "lower_legs", "head"}
    assert r.frames == m.frames and r.cd == pytest.approx(m.cd, rel=2e-3) and r.nml == pytest.approx(m.nml, rel=2e-3)
    assert sum(x.cd_share for x in r.regions.values()) == pytest.approx(1.0, abs=1e-9)
    assert sum(x.scan_points for x in r.regions.values()) == len(dataset.scan("test", 0)[0])
    assert sum(x.pred_points for x in r.regions.values()) == avatar.num_points
    assert all(0 <= x.weight_distance <= 1 + 1e-6 and 0 <= x.leg_blend <= 1 for x in r.regions.values())
    with pytest.raises(skirt.SkirtError) as e:
        avatar.evaluate_regions(ctx, dataset, "validation")
    assert e.value.status == skirt.Status.INVALID_ARGUMENT


def test_training_cancelled_and_bad_overrides(ctx, dataset, tiny):
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Avatar.train(ctx, dataset, overrides={"fine": {"width": 8}})
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
    stages = []

    def stop(stage, fraction, message):
        stages.append(stage)
        return True

    with pytest.raises(skirt.SkirtError) as e:
        skirt.Avatar.train(ctx, dataset, overrides=tiny, progress=stop)
    assert e.value.status == skirt.Status.CANCELLED
    assert stages and stages[0] in ("coarse", "fine")
