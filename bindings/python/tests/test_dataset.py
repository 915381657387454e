"""test_dataset.py: datasets through the Python package: synthesis, reading frames, reopening,
malformed folders and cancellation."""
import json
import shutil

import numpy as np
import pytest

import skirt


def test_frames_scans_and_poses(dataset):
    assert dataset.frame_count("train") == 2 and dataset.frame_count(skirt.Split.TEST) == 1
    pts, nrm = dataset.scan("train", 0)
    assert pts.shape == nrm.shape and pts.shape[1] == 3 and 500 < len(pts) <= 2000
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-3)
    assert dataset.joints == 24
    pose, trans = dataset.pose("test", 0)
    assert pose.shape == (72,) and trans.shape == (3,) and np.isfinite(pose).all()
    with pytest.raises(skirt.SkirtError) as e:
        dataset.scan("train", 5)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
    with pytest.raises(skirt.SkirtError) as e:
        dataset.pose("train", 0, joints=10)  # too small a buffer
    assert e.value.status == skirt.Status.INVALID_SIZE
    with pytest.raises(skirt.SkirtError):
        dataset.frame_count("validation")


def test_reopen_gives_the_same_frames(dataset):
    with skirt.Dataset.open(dataset.folder) as d:
        a, _ = d.scan("train", 1)
        b, _ = dataset.scan("train", 1)
        np.testing.assert_array_equal(a, b)


def test_malformed_folders(dataset, tmp_path):
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Dataset.open(tmp_path / "nowhere")
    assert e.value.status in (skirt.Status.IO, skirt.Status.FORMAT)
    broken = tmp_path / "broken"
    shutil.copytree(dataset.folder, broken)
    (broken / "subject.json").write_text("{ not json")
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Dataset.open(broken)
    assert e.value.status == skirt.Status.FORMAT and "subject.json" in e.value.message
    # A frame file cut short.
    shutil.rmtree(broken)
    shutil.copytree(dataset.folder, broken)
    frame = sorted(p for p in broken.rglob("*") if p.is_file() and p.suffix in (".ply", ".npz"))[0]
    frame.write_bytes(frame.read_bytes()[:100])
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Dataset.open(broken)
    assert e.value.status == skirt.Status.FORMAT and frame.name in e.value.message


def test_synthesis_cancelled_by_progress(ctx, tmp_path):
    seen = []

    def stop(stage, fraction, message):
        seen.append((stage, fraction))
        return True

    with pytest.raises(skirt.SkirtError) as e:
        skirt.Dataset.synthesize(ctx, tmp_path / "c", outfit="short_skirt", train_frames=2, test_frames=1,
                                 scan_points=500, use_bvh=False, progress=stop)
    assert e.value.status == skirt.Status.CANCELLED
    assert seen and seen[0][0] == "synth" and 0 < seen[0][1] <= 1


def test_bad_synthesis_options(ctx, tmp_path):
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Dataset.synthesize(ctx, tmp_path / "x", train_frames=0)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Dataset.synthesize(ctx, tmp_path / "y", outfit="kilt", train_frames=1, test_frames=1)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
