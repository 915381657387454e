"""cluster.py: many subjects, one training run each, as Ray tasks (`python -m skirt.cluster`).

Each dataset folder becomes one task that trains an avatar with checkpoints in
<out>/<subject>/checkpoints, so a task that Ray retries after its worker died resumes from the last
checkpoint instead of starting again. The driver writes <out>/summary.json and <out>/summary.md
(subject, status, attempts, epochs, CD/NML on the test split, time) atomically whenever a task ends, and
prints progress read from each subject's progress.json. Ray (PyPI `ray`) is needed only here.

    python -m skirt.cluster train DATA_A DATA_B ... --out runs/ [--preset quick] [--config cfg.json]
                                  [--address auto] [--cpus-per-task 2] [--gpus-per-task 0]
"""
import argparse
import json
import os
import re
import socket
import sys
import tempfile
import time

SUMMARY_FIELDS = ("subject", "status", "attempts", "resumed", "epochs", "cd_1e4", "nml_1e1", "seconds", "message")


def write_atomic(path, text):
    """Writes text to path through a temp file in the same folder and a rename: readers never see half."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def subject_names(datasets):
    """One unique folder name per dataset (its base name; a suffix where two share one)."""
    names, seen = [], {}
    for d in datasets:
        base = os.path.basename(os.path.normpath(d)) or "subject"
        n = seen.get(base, 0)
        seen[base] = n + 1
        names.append(base if n == 0 else f"{base}-{n + 1}")
    return names


def _read_json(path, default=None):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return default


def _append_line(path, record):
    with open(path, "a") as f:
        f.write(json.dumps(record) + "\n")
        f.flush()
        os.fsync(f.fileno())


def attempts_of(folder):
    """The attempt records of a subject folder (one JSON object per line; a torn last line is skipped)."""
    out = []
    try:
        with open(os.path.join(folder, "attempts.jsonl")) as f:
            for line in f:
                try:
                    out.append(json.loads(line))
                except ValueError:
                    pass
    except OSError:
        pass
    return out


def first_epoch(message):
    """The epoch number (1-based) in a training progress message ("epoch 3/10 step ..."), else 0."""
    m = re.match(r"epoch (\d+)/", message or "")
    return int(m.group(1)) if m else 0


def train_subject(dataset, folder, preset, method, overrides):
    """One subject's whole job: train (resuming from its checkpoints), evaluate on the test split, save.
    Runs inside a Ray worker (or directly); returns the summary row."""
    import skirt  # imported in the worker, after Ray has set its environment (thread count, devices)

    os.makedirs(folder, exist_ok=True)
    ckpt = os.path.join(folder, "checkpoints")
    os.makedirs(ckpt, exist_ok=True)
    avatar_path = os.path.join(folder, "avatar.avatar")
    att_path = os.path.join(folder, "attempts.jsonl")
    earlier = [a for a in attempts_of(folder) if "pid" in a]
    attempt = len(earlier) + 1
    found = sorted(f for f in os.listdir(ckpt) if f.endswith(".ckpt"))
    _append_line(att_path, {"attempt": attempt, "pid": os.getpid(), "host": socket.gethostname(),
                            "start": time.time(), "checkpoints": found})
    t0 = earlier[0]["start"] if earlier else time.time()  # "seconds": since the first attempt began
    first = {}  # stage -> (fraction, message) of this attempt's first progress report in it
    last_write = [0.0]

    def progress(stage, fraction, message):
        if stage not in first:
            first[stage] = (fraction, message)
            _append_line(att_path, {"attempt": attempt, "first_of_stage": stage, "fraction": fraction,
                                    "message": message})
        now = time.time()
        if now - last_write[0] > 1.0:
            last_write[0] = now
            write_atomic(os.path.join(folder, "progress.json"),
                         json.dumps({"stage": stage, "fraction": fraction, "message": message, "time": now}))
        return False

    cfg = skirt.config(preset, method, overrides)
    with skirt.Context() as ctx, skirt.Dataset.open(dataset) as data:
        if os.path.exists(avatar_path):  # finished before (a retry after the save): evaluate only
            avatar = skirt.Avatar.load(avatar_path)
        else:
            avatar = skirt.Avatar.train(ctx, data, preset=preset, method=method, overrides=overrides,
                                        checkpoint_dir=ckpt, resume=True, progress=progress)
            avatar.save(avatar_path)
        with avatar:
            m = avatar.evaluate(ctx, data, "test")
    # Resumed: checkpoints were there and the run skipped epochs (the coarse stage, or its first epoch).
    resumed = bool(found) and bool(first) and ("coarse" not in first or first_epoch(first["coarse"][1]) > 1)
    return {"subject": os.path.basename(folder), "status": "done", "attempts": attempt, "resumed": resumed,
            "epochs": cfg.get("fine", {}).get("epochs"), "cd_1e4": m.cd * 1e4, "nml_1e1": m.nml * 10,
            "seconds": round(time.time() - t0, 1), "message": ""}


def summary_markdown(rows):
    lines = ["| " + " | ".join(SUMMARY_FIELDS) + " |", "|" + "---|" * len(SUMMARY_FIELDS)]
    for r in rows:
        cells = []
        for k in SUMMARY_FIELDS:
            v = r.get(k, "")
            cells.append(f"{v:.3f}" if isinstance(v, float) else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summary(out, rows):
    ordered = sorted(rows.values(), key=lambda r: r["subject"])
    write_atomic(os.path.join(out, "summary.json"), json.dumps(ordered, indent=1) + "\n")
    write_atomic(os.path.join(out, "summary.md"), summary_markdown(ordered))


def run(datasets, out, preset="quick", method="skirt", overrides=None, address=None, cpus_per_task=1,
        gpus_per_task=0, max_retries=3, poll_seconds=2.0, log=print):
    """Trains every dataset as a Ray task; returns the summary rows (also in <out>/summary.json)."""
    import ray

    os.makedirs(out, exist_ok=True)
    names = subject_names(datasets)
    # PoCL's CPU device starts one thread per core unless told; a task gets the cores Ray gave it.
    env = {"POCL_CPU_MAX_CU_NUM": str(cpus_per_task), "POCL_MAX_PTHREAD_COUNT": str(cpus_per_task)}
    for k in ("SKIRT_LIBRARY", "SKIRT_PLATFORM", "SKIRT_DEVICE", "SKIRT_CACHE_DIR"):
        if k in os.environ:
            env[k] = os.environ[k]
    ray.init(address=address, runtime_env={"env_vars": env}, log_to_driver=False, include_dashboard=False,
             ignore_reinit_error=True)
    task = ray.remote(train_subject).options(num_cpus=cpus_per_task, num_gpus=gpus_per_task,
                                             max_retries=max_retries, retry_exceptions=False)
    rows = {n: {"subject": n, "status": "pending", "attempts": 0} for n in names}
    write_summary(out, rows)
    refs = {}
    for d, n in zip(datasets, names):
        refs[task.remote(os.path.abspath(d), os.path.join(os.path.abspath(out), n), preset, method, overrides)] = n
    shown = {}
    start = time.time()
    while refs:
        ready, _ = ray.wait(list(refs), num_returns=1, timeout=poll_seconds)
        for ref in ready:
            n = refs.pop(ref)
            try:
                rows[n] = ray.get(ref)
            except Exception as e:  # a skirt error inside the task, or a worker that died max_retries+1 times
                cause = getattr(e, "cause", None) or e
                tries = sum("pid" in a for a in attempts_of(os.path.join(out, n)))
                rows[n] = {"subject": n, "status": "failed", "attempts": tries,
                           "message": str(cause).strip().splitlines()[-1][:300] if str(cause).strip() else type(e).__name__}
            write_summary(out, rows)
            r = rows[n]
            log(f"[{time.time() - start:7.1f}s] {n}: {r['status']}"
                + (f"  CD {r['cd_1e4']:.3f}e-4  NML {r['nml_1e1']:.3f}e-1  attempts {r['attempts']}"
                   if r["status"] == "done" else f"  {r.get('message', '')}"))
        for n in refs.values():
            p = _read_json(os.path.join(out, n, "progress.json"))
            if p and shown.get(n) != (p["stage"], round(p["fraction"], 1)):
                shown[n] = (p["stage"], round(p["fraction"], 1))
                log(f"[{time.time() - start:7.1f}s] {n}: {p['stage']} {100 * p['fraction']:3.0f}%  {p['message']}")
    ray.shutdown()
    return sorted(rows.values(), key=lambda r: r["subject"])


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m skirt.cluster", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("train", help="train one avatar per dataset folder as Ray tasks")
    t.add_argument("datasets", nargs="+", help="dataset folders (one subject/outfit each)")
    t.add_argument("--out", required=True, help="shared folder: <out>/<subject>/{checkpoints,avatar.avatar}")
    t.add_argument("--preset", default="quick")
    t.add_argument("--method", default="skirt")
    t.add_argument("--config", help="JSON file of config overrides")
    t.add_argument("--address", default=None, help="Ray cluster address ('auto', host:port); default: a local one")
    t.add_argument("--cpus-per-task", type=int, default=1, help="CPU threads per task (PoCL's thread count)")
    t.add_argument("--gpus-per-task", type=float, default=0, help="GPUs per task (Ray sets CUDA_VISIBLE_DEVICES)")
    t.add_argument("--max-retries", type=int, default=3, help="retries of a task whose worker died")
    a = ap.parse_args(argv)
    overrides = None
    if a.config:
        with open(a.config) as f:
            overrides = json.load(f)
    for d in a.datasets:
        if not os.path.isfile(os.path.join(d, "subject.json")):
            ap.error(f"{d}: not a dataset folder (no subject.json)")
    rows = run(a.datasets, a.out, a.preset, a.method, overrides, a.address, a.cpus_per_task, a.gpus_per_task,
               a.max_retries)
    sys.stdout.write(summary_markdown(rows))
    return 0 if all(r["status"] == "done" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
