"""test_cluster.py: skirt.cluster on a real local Ray cluster started here (a head and a second node on the
loopback address): three tiny synthetic subjects and a damaged one; the worker training one of them is
killed with SIGKILL mid-training, and Ray's retry must resume that subject from its checkpoint, not
restart it; the damaged one fails once (not retried) with the reader's message; the summary is complete
and every file it names loads."""
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pytest

ray = pytest.importorskip("ray", reason="ray is not installed (run_tests.sh cluster installs it from PyPI)")
import skirt  # noqa: E402
import skirt.cluster  # noqa: E402

TINY = {"scan_points": 1500, "checkpoint_every": 1,
        "coarse": {"query_res": 32, "epochs": 2, "code_dim": 16, "width": 32},
        "fine": {"query_res": 32, "epochs": 10, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
                 "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 5},
        "field": {"res_xy": 24, "res_z": 10}, "batch": 2}
RAY_BIN = os.path.join(os.path.dirname(sys.executable), "ray")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_cli(*args, timeout=120):
    r = subprocess.run([RAY_BIN, *args], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"ray {' '.join(args)} failed:\n{r.stdout}\n{r.stderr}"


@pytest.fixture(scope="module")
def cluster():
    """A head node and one more node, one CPU each, on 127.0.0.1, with token authentication (Ray's
    default since 2.5x: a token file of our own for every process here); stopped at the end."""
    tmp = tempfile.mkdtemp(prefix="/tmp/rsk")  # Ray's socket paths must stay short
    token = os.path.join(tmp, "auth_token")
    with open(token, "w") as f:
        f.write(secrets.token_hex(32))
    os.environ["RAY_AUTH_TOKEN_PATH"] = token  # inherited by `ray start`, the driver and its workers
    os.environ["RAY_worker_niceness"] = "0"  # Ray's default (15) starves the workers beside other tests
    port = free_port()
    common = ["--num-cpus", "1", "--num-gpus", "0", "--object-store-memory", str(100 << 20), "--disable-usage-stats"]
    try:
        ray_cli("start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port), "--include-dashboard",
                "false", "--temp-dir", tmp, *common)
        ray_cli("start", "--address", f"127.0.0.1:{port}", *common)
        yield f"127.0.0.1:{port}"
    finally:
        subprocess.run([RAY_BIN, "stop", "--force"], capture_output=True, timeout=120)
        shutil.rmtree(tmp, ignore_errors=True)


def attempts(folder):
    return [json.loads(line) for line in open(os.path.join(folder, "attempts.jsonl")) if line.strip()]


def test_three_subjects_one_killed_resumes(cluster, tmp_path):
    with skirt.Context() as ctx:
        datasets = []
        for name, outfit in (("alice", "short_skirt"), ("bob", "tshirt_trousers"), ("carol", "long_skirt")):
            d = tmp_path / "data" / name
            skirt.Dataset.synthesize(ctx, d, outfit=outfit, train_frames=4, test_frames=2, scan_points=1500,
                                     use_bvh=False).close()
            datasets.append(str(d))
    broken = tmp_path / "data" / "dave"  # a damaged dataset: its task fails once, with the reader's message
    broken.mkdir()
    (broken / "subject.json").write_text('{"body": ')
    datasets.append(str(broken))
    cfg = tmp_path / "tiny.json"
    cfg.write_text(json.dumps(TINY))
    out = tmp_path / "runs"
    log = open(tmp_path / "driver.log", "w")
    driver = subprocess.Popen([sys.executable, "-m", "skirt.cluster", "train", *datasets, "--out", str(out),
                               "--address", cluster, "--config", str(cfg), "--cpus-per-task", "1",
                               "--max-retries", "2"], stdout=log, stderr=subprocess.STDOUT)
    victim = out / "alice"
    killed = None
    deadline = time.time() + 600
    try:
        # Kill alice's worker once its fine stage has written a checkpoint and is still running.
        while killed is None and driver.poll() is None and time.time() < deadline:
            time.sleep(0.05)
            if not (victim / "checkpoints" / "fine.ckpt").exists() or (victim / "avatar.avatar").exists():
                continue
            starts = [a for a in attempts(victim) if "pid" in a]
            if starts:
                killed = starts[-1]["pid"]
                os.kill(killed, signal.SIGKILL)
        assert killed is not None, "alice finished (or the driver ended) before it could be killed:\n" + \
            (tmp_path / "driver.log").read_text()
        rc = driver.wait(timeout=max(1, deadline - time.time()))
    finally:
        if driver.poll() is None:
            driver.kill()
        log.close()
    text = (tmp_path / "driver.log").read_text()
    assert rc == 1, text  # dave failed

    rows = {r["subject"]: r for r in json.loads((out / "summary.json").read_text())}
    assert sorted(rows) == ["alice", "bob", "carol", "dave"], rows
    dave = rows.pop("dave")
    assert dave["status"] == "failed" and dave["attempts"] == 1 and "subject.json" in dave["message"], dave
    for name, r in rows.items():
        assert r["status"] == "done", r
        assert r["cd_1e4"] > 0 and r["nml_1e1"] > 0, r
        assert r["epochs"] == TINY["fine"]["epochs"], r
        with skirt.Avatar.load(out / name / "avatar.avatar") as a:
            assert a.num_points > 0
    assert "| alice | done |" in (out / "summary.md").read_text()

    # alice: a second attempt that started from the fine checkpoint, past the fine stage's first epoch.
    a = attempts(victim)
    starts = [x for x in a if "pid" in x]
    assert len(starts) == 2 and starts[0]["pid"] == killed and starts[1]["pid"] != killed, a
    assert "fine.ckpt" in starts[1]["checkpoints"], a
    # Its second attempt never reported the (finished) coarse stage, and its fine stage began past epoch 1.
    second = {x["first_of_stage"]: x for x in a if x.get("attempt") == 2 and "first_of_stage" in x}
    assert "coarse" not in second and "fine" in second, a
    assert skirt.cluster.first_epoch(second["fine"]["message"]) >= 2, a
    assert rows["alice"]["attempts"] == 2 and rows["alice"]["resumed"] is True, rows["alice"]
    for name in ("bob", "carol"):
        assert rows[name]["attempts"] == 1 and rows[name]["resumed"] is False, rows[name]

    # Nothing half-written anywhere: no temp files of the atomic writers.
    leftovers = [p for p in out.rglob("*") if ".tmp" in p.name]
    assert not leftovers, leftovers
