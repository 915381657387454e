#!/usr/bin/env python3
"""bench_vs_torch_join.py: the glue of scripts/bench_vs_torch.sh (standard library only).

  --torch-args SKIRT_JSON LABEL      prints the command-line size flags of bench/torch_train_step.py
                                     for the FineStep of that preset, as bench_train_step measured it
  --join SKIRT_JSON DIR OUT_JSON     joins skirt's FineStep counters with DIR/torch_<label>.json into
                                     OUT_JSON ({"<label>": {"skirt_step_ms", "torch_step_ms", "ratio",
                                     "phases": {...}}}, ratio = skirt / torch) and prints the table
"""
import json
import os
import sys

SIZE_FLAGS = [("batch", "--batch"), ("queries", "--queries"), ("scan_points", "--scan-points"),
              ("joints", "--joints"), ("posmap_res", "--posmap-res"), ("unet_nf", "--unet-nf"),
              ("pose_feat", "--pose-feat"), ("geom_feat", "--geom-feat"),
              ("geom_map_res", "--geom-map-res"), ("width", "--width"), ("lbs_width", "--lbs-width"),
              ("lbs_pe_freqs", "--lbs-pe-freqs")]


def fine_steps(path):
    """label -> counters of each BM_FineStep run (the median aggregate when repetitions were used)."""
    with open(path) as f:
        doc = json.load(f)
    runs = {}
    for b in doc["benchmarks"]:
        if not b["name"].startswith("BM_FineStep") or b.get("error_occurred"):
            continue
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        runs[b.get("label", "")] = b
    return runs


def torch_args(path, label):
    b = fine_steps(path).get(label)
    if b is None:
        sys.exit(f"bench_vs_torch_join: no FineStep '{label}' in {path}")
    return " ".join(f"{flag} {int(round(b[key]))}" for key, flag in SIZE_FLAGS)


def ratio(a, b):
    return a / b if a and b else None


def join(skirt_path, folder, out_path):
    result = {}
    for label, b in fine_steps(skirt_path).items():
        tpath = os.path.join(folder, f"torch_{label}.json")
        if not os.path.exists(tpath):
            continue
        with open(tpath) as f:
            t = json.load(f)
        phases = {}
        names = sorted({k[:-3] for k in b if k.endswith("_ms") and k not in ("step_ms", "phase_sum_ms")}
                       | set(t.get("phases", {})))
        for name in names:
            s_ms, t_ms = b.get(name + "_ms"), t.get("phases", {}).get(name)
            phases[name] = {"skirt_ms": s_ms, "torch_ms": t_ms, "ratio": ratio(s_ms, t_ms)}
        result[label] = {"skirt_step_ms": b["step_ms"], "torch_step_ms": t["step_ms"],
                         "ratio": ratio(b["step_ms"], t["step_ms"]),
                         "skirt_phase_sum_ms": b.get("phase_sum_ms"),
                         "torch_phase_sum_ms": t.get("phase_sum_ms"),
                         "torch": {k: t.get(k) for k in ("torch_version", "threads", "knn_method")},
                         "sizes": {k: b.get(k) for k, _ in SIZE_FLAGS}, "phases": phases}
    tmp = out_path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(result, f, indent=2)
    os.replace(tmp, out_path)
    for label, r in result.items():
        print(f"\n{label}: skirt {r['skirt_step_ms']:.0f} ms, torch {r['torch_step_ms']:.0f} ms, "
              f"ratio {r['ratio']:.2f} (skirt / torch; torch knn: {r['torch']['knn_method']})")
        print(f"  {'phase':<12} {'skirt ms':>10} {'torch ms':>10} {'ratio':>7}")
        for name, p in r["phases"].items():
            fmt = lambda v, f: format(v, f) if v is not None else "-"
            print(f"  {name:<12} {fmt(p['skirt_ms'], '10.1f')} {fmt(p['torch_ms'], '10.1f')} "
                  f"{fmt(p['ratio'], '7.2f')}")
    print(f"\nwritten: {out_path}")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--torch-args":
        print(torch_args(sys.argv[2], sys.argv[3]))
    elif len(sys.argv) == 5 and sys.argv[1] == "--join":
        join(sys.argv[2], sys.argv[3], sys.argv[4])
    else:
        sys.exit(__doc__)
