"""test_progress.py: evaluation's progress and cancellation through the Python bindings, and
training's single estimate (the fraction is the whole job's time share, ending at 1)."""
import pytest

import skirt


def test_evaluate_progress_matches_plain(ctx, avatar, dataset):
    calls = []

    def record(stage, fraction, message):
        calls.append((stage, fraction, message))

    plain = avatar.evaluate(ctx, dataset, "test")
    with_progress = avatar.evaluate(ctx, dataset, "test", progress=record)
    assert with_progress.cd == plain.cd and with_progress.frames == plain.frames == 1
    assert calls[0] == ("evaluate", 0.0, "frames 0/1")
    assert calls[-1] == ("evaluate", 1.0, "frames 1/1")
    up = avatar.evaluate(ctx, dataset, "test", upsample_loops=1, upsample_samples=30, progress=record)
    assert up.radius_mean > 0 and calls[-1][1] == 1.0


def test_evaluate_cancelled(ctx, avatar, dataset):
    with pytest.raises(skirt.SkirtError) as e:
        avatar.evaluate(ctx, dataset, "test", progress=lambda stage, fraction, message: True)
    assert e.value.status == skirt.Status.CANCELLED
    assert "cancelled" in str(e.value)

    def boom(stage, fraction, message):
        raise KeyError("from the callback")

    with pytest.raises(KeyError):
        avatar.evaluate(ctx, dataset, "test", progress=boom)
    assert avatar.evaluate(ctx, dataset, "test").frames == 1  # still usable


def test_training_fraction_is_one_estimate(ctx, dataset, tiny):
    seen = []
    with skirt.Avatar.train(ctx, dataset, overrides=tiny, progress=lambda s, f, m: seen.append((s, f, m))):
        pass
    stages = [s for s, _, _ in seen]
    assert stages[0] == "coarse" and "field" in stages and stages[-1] == "fine"
    assert all(0.0 <= f <= 1.0 for _, f, _ in seen)
    assert seen[-1][1] == 1.0
    assert not any("eta" in m for _, _, m in seen)
