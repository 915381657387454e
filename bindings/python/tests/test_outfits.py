"""test_outfits.py: several outfits in one avatar and a new outfit fitted to one scan, through the
Python package (tiny sizes: this checks the plumbing; test_model_outfits.cpp checks what is learnt)."""
import os
import tempfile

import numpy as np
import pytest

import skirt
from conftest import tiny_dataset


@pytest.fixture(scope="module")
def second(ctx, tmp_path_factory):
    with tiny_dataset(ctx, tmp_path_factory, "dress", "long_dress") as d:
        yield d


def test_two_outfits_train_select_and_save(ctx, dataset, second, tiny, tmp_path):
    with skirt.Avatar.train_outfits(ctx, [dataset, second], overrides=tiny) as a:
        assert a.outfits == ["short_skirt", "long_dress"]
        assert a.outfit == "short_skirt"
        pose, _ = dataset.pose("test", 0)
        skirt_pts, _ = a.animate(ctx, pose)
        a.select_outfit("long_dress")
        assert a.outfit == "long_dress"
        dress_pts, _ = a.animate(ctx, pose)
        assert not np.allclose(skirt_pts, dress_pts)  # each outfit animates its own code
        with pytest.raises(skirt.SkirtError) as e:
            a.select_outfit("jacket")
        assert e.value.status == skirt.Status.INVALID_ARGUMENT and "long_dress" in e.value.message
        a.save(tmp_path / "two.avatar")
        with skirt.Avatar.load(tmp_path / "two.avatar") as b:
            assert b.outfits == ["short_skirt", "long_dress"] and b.outfit == "long_dress"
            np.testing.assert_array_equal(b.animate(ctx, pose)[0], dress_pts)
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Avatar.train_outfits(ctx, [dataset, second], names=["a", "a"], overrides=tiny)
    assert "must differ" in e.value.message


def test_fit_from_arrays_and_files(ctx, avatar, dataset, second):
    with _copy(avatar) as a:
        pts, nrm = second.scan("train", 0)
        pose, trans = second.pose("train", 0)
        stages = set()
        a.fit(ctx, "dress", scan_points=pts, scan_normals=nrm, pose=pose, trans=trans, coarse_steps=2, fine_steps=2,
              progress=lambda s, f, m: stages.add(s))
        assert stages == {"coarse", "fine"}
        assert a.outfits == ["short_skirt", "dress"]
        frame = second.folder / "frames" / "train" / "frame_0000"
        a.fit(ctx, "dress2", scan_ply=f"{frame}.ply", pose_npz=f"{frame}.npz", coarse_steps=1, fine_steps=1)
        assert a.outfits[-1] == "dress2"
        with pytest.raises(skirt.SkirtError) as e:  # the name is taken
            a.fit(ctx, "dress", scan_points=pts, scan_normals=nrm, pose=pose, coarse_steps=1, fine_steps=1)
        assert e.value.status == skirt.Status.INVALID_ARGUMENT and "already has" in e.value.message
        bad = np.array(pose, np.float32)
        bad[3] = np.nan
        with pytest.raises(skirt.SkirtError) as e:
            a.fit(ctx, "nan", scan_points=pts, scan_normals=nrm, pose=bad)
        assert e.value.status == skirt.Status.INVALID_VALUE
        with pytest.raises(skirt.SkirtError) as e:
            a.fit(ctx, "missing", scan_ply=str(frame) + ".nope", pose_npz=f"{frame}.npz")
        assert e.value.status == skirt.Status.IO and "no such file" in e.value.message
        with pytest.raises(skirt.SkirtError) as e:  # cancelled: nothing added
            a.fit(ctx, "cancelled", scan_points=pts, scan_normals=nrm, pose=pose, progress=lambda s, f, m: True)
        assert e.value.status == skirt.Status.CANCELLED
        assert "cancelled" not in a.outfits


def _copy(avatar):
    """A copy of the session's avatar (fitting adds outfits to it)."""
    d = tempfile.mkdtemp()
    path = os.path.join(d, "copy.avatar")
    avatar.save(path)
    return skirt.Avatar.load(path)
