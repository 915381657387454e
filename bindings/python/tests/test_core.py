"""test_core.py: versions, statuses, devices and contexts through the Python package."""
import numpy as np
import pytest

import skirt


def test_versions_and_status_strings():
    assert skirt.library_version() == skirt.__version__
    assert skirt.status_string(skirt.Status.OK) == "success"
    for s in skirt.Status:
        assert skirt.status_string(s)


def test_error_carries_status_and_message():
    e = skirt.SkirtError(5, "x.avt: damaged")
    assert e.status is skirt.Status.FORMAT and e.message == "x.avt: damaged" and "FORMAT" in str(e)
    assert skirt.SkirtError(99, "m").status == 99  # codes from a newer library stay usable


def test_devices_and_context(ctx):
    devs = skirt.devices()
    assert devs and all(d.device_name for d in devs)
    d = ctx.device()
    assert d.device_name in [x.device_name for x in devs]
    assert d.type in ("gpu", "cpu", "accelerator", "any")
    info = ctx.info()
    assert isinstance(info, dict) and info
    clc, clq = ctx.cl_handles()
    assert clc and clq


def test_context_from_cl_borrows_the_hosts_objects(ctx):
    clc, clq = ctx.cl_handles()
    with skirt.Context.from_cl(clc, clq) as borrowed:
        assert borrowed.device().device_name == ctx.device().device_name
    assert ctx.gemm_selftest(256, 32, 32, 1)["gflops"] > 0  # still usable after the borrower closed
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Context.from_cl(0, clq)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT


def test_unknown_device_is_no_device():
    with pytest.raises(skirt.SkirtError) as e:
        skirt.Context(device_name="no-such-device-anywhere", use_environment=False)
    assert e.value.status == skirt.Status.NO_DEVICE
    with pytest.raises(skirt.SkirtError):
        skirt.Context(device_type="quantum")


def test_gemm_selftest_and_warmup(ctx):
    r = ctx.gemm_selftest(512, 32, 32, 2)
    assert r["max_rel_error"] < 1e-5 and r["path"]
    with pytest.raises(skirt.SkirtError) as e:
        ctx.gemm_selftest(0, 5, 0, 1)
    assert e.value.status == skirt.Status.INVALID_SIZE
    assert "5" in ctx.last_error or ctx.last_error
    ctx.warmup()


def test_tune_cancelled_by_progress(ctx):
    calls = []

    def stop(stage, fraction, message):
        calls.append(stage)
        return True

    with pytest.raises(skirt.SkirtError) as e:
        ctx.tune(fraction=0.001, m=256, n=32, k=32, progress=stop)
    assert e.value.status == skirt.Status.CANCELLED
    assert calls == ["baseline"]  # the first step asks, before any tuner runs
    with pytest.raises(skirt.SkirtError) as e:
        ctx.tune(fraction=2.0)
    assert e.value.status == skirt.Status.INVALID_ARGUMENT


def test_exception_in_progress_is_reraised(ctx):
    def boom(stage, fraction, message):
        raise KeyError("from the callback")

    with pytest.raises(KeyError):
        ctx.tune(progress=boom)


def test_closed_context_raises():
    c = skirt.Context()
    c.close()
    c.close()  # idempotent
    with pytest.raises(skirt.SkirtError) as e:
        c.device()
    assert e.value.status == skirt.Status.INVALID_ARGUMENT
    with pytest.raises(skirt.SkirtError):
        skirt.Body.procedural().pose(c, np.zeros(72))


def test_explicit_library_path_is_not_replaced(tmp_path):
    import os
    import subprocess
    import sys
    env = dict(os.environ, SKIRT_LIBRARY=str(tmp_path / "libnothere.so"))
    r = subprocess.run([sys.executable, "-c", "import skirt"], env=env, capture_output=True, text=True)
    assert r.returncode != 0 and "SKIRT_LIBRARY" in r.stderr and "libnothere.so" in r.stderr
