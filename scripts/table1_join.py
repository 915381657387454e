#!/usr/bin/env python3
"""table1_join.py: joins the metrics.json files `skirt demo` writes (one folder per outfit under the
given folder) into the paper's Table 1 layout, as Markdown on stdout: CD (x1e-4 m^2), NML (x1e-1) and
point uniformity (kNN radius mean / std, mm) per outfit and method, the best CD and NML in bold, and
SkiRT's CD against POP's.

Given several folders (one per run, e.g. per seed: table1.sh with SEEDS), it prints each run's table and
then their means with standard errors, SkiRT's gaps to POP as mean (standard error) over the runs, and
issue 15's two tests on those means: CD below POP's and NML within 2 % of POP's, each "yes" only when
the mean plus one standard error passes. On two CPU threads
every run is a new sample (float atomics), so one run's gap is not a finding; the means are."""
import json
import math
import pathlib
import statistics
import sys

ORDER = ["pop", "pop_up", "ablation_a", "ablation_b", "ablation_c", "skirt"]
LABEL = {"pop": "POP", "pop_up": "POP + adpt. up.", "ablation_a": "(a) POP + adaptive rgl.",
         "ablation_b": "(b) POP + field weights", "ablation_c": "(c) POP + predicted weights",
         "skirt": "SkiRT (full)"}
NML_MARGIN = 2.0  # per cent: "NML within 2 % of POP's"


def load(folder):
    """{outfit: metrics.json of that outfit's demo run} under folder."""
    runs = sorted(pathlib.Path(folder).glob("*/metrics.json"))
    if not runs:
        sys.exit(f"table1_join: no */metrics.json under {folder}")
    metrics = [json.loads(p.read_text()) for p in runs]
    return {m["outfit"]: m for m in metrics}


def gap(rows, key):
    """SkiRT's metric against POP's in per cent."""
    return 100 * (rows["skirt"][key] / rows["pop"][key] - 1)


def one_table(runs):
    print("| outfit | method | CD (x1e-4 m^2) | NML (x1e-1) | kNN radius mean (mm) | radius std (mm) | training (s) |")
    print("|---|---|---|---|---|---|---|")
    notes = []
    for outfit, run in runs.items():
        rows = {m["method"]: m for m in run["methods"]}
        scored = [m for k, m in rows.items() if k != "pop_up"]  # upsampling is a visual post-process
        best_cd = min(m["cd"] for m in scored)
        best_nml = min(m["nml"] for m in scored)
        for key in ORDER:
            if key not in rows:
                continue
            m = rows[key]
            cd = f"{m['cd'] * 1e4:.2f}"
            nml = f"{m['nml'] * 10:.3f}"
            if key != "pop_up" and m["cd"] == best_cd:
                cd = f"**{cd}**"
            if key != "pop_up" and m["nml"] == best_nml:
                nml = f"**{nml}**"
            print(f"| {outfit} | {LABEL[key]} | {cd} | {nml} | {m['radius_mean'] * 1e3:.1f} | "
                  f"{m['radius_std'] * 1e3:.1f} | {m['train_seconds']:.0f} |")
        if "skirt" in rows and "pop" in rows:
            d = gap(rows, "cd")
            notes.append(f"{outfit}: SkiRT's CD is {abs(d):.1f} % {'below' if d < 0 else 'above'} POP's "
                         f"({run['train_frames']} train / {run['test_frames']} test frames)")
    print()
    for n in notes:
        print(f"- {n}")
    device = next(iter(runs.values()))["device"]
    print("\nBold: the best CD and NML per outfit among the trained methods (POP + adpt. up. is the "
          "post-process, shown for its uniformity). Device: " + device + ".")


def mean_se(values):
    """Mean and standard error (nan for one value)."""
    m = statistics.mean(values)
    return m, statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else float("nan")


def decide(mean, se, limit):
    """Whether a mean gap is at most `limit`: "yes" only when one standard error above the mean still is
    (a single run, with no error estimate, never decides), "no" when the mean is above it, "within noise"
    between."""
    if mean > limit:
        return "no"
    return "yes" if not math.isnan(se) and mean + se <= limit else "within noise"


def summary(folders, all_runs):
    outfits = sorted(set().union(*all_runs))
    print(f"\n## Mean over {len(folders)} runs ({', '.join(str(f) for f in folders)})\n")
    print("| outfit | method | runs | CD (x1e-4 m^2) | NML (x1e-1) |")
    print("|---|---|---|---|---|")
    verdicts = []
    for outfit in outfits:
        per_run = [{m["method"]: m for m in r[outfit]["methods"]} for r in all_runs if outfit in r]
        for key in ORDER:
            have = [rows[key] for rows in per_run if key in rows]
            if not have:
                continue
            cd, cd_se = mean_se([m["cd"] * 1e4 for m in have])
            nml, nml_se = mean_se([m["nml"] * 10 for m in have])
            print(f"| {outfit} | {LABEL[key]} | {len(have)} | {cd:.2f} ± {cd_se:.2f} | {nml:.3f} ± {nml_se:.3f} |")
        pairs = [rows for rows in per_run if "skirt" in rows and "pop" in rows]
        if pairs:
            dcd, dcd_se = mean_se([gap(rows, "cd") for rows in pairs])
            dn, dn_se = mean_se([gap(rows, "nml") for rows in pairs])
            verdicts.append(
                f"{outfit} ({len(pairs)} runs): SkiRT vs POP CD {dcd:+.1f} % (se {dcd_se:.1f}), NML {dn:+.1f} % "
                f"(se {dn_se:.1f}); CD below POP's: {decide(dcd, dcd_se, 0.0)}, NML within "
                f"{NML_MARGIN:g} %: {decide(dn, dn_se, NML_MARGIN)}")
    print("\n± is the standard error over runs. On the mean gaps:\n")
    for v in verdicts:
        print(f"- {v}")


def main(folders):
    all_runs = [load(f) for f in folders]
    for folder, runs in zip(folders, all_runs):
        if len(folders) > 1:
            print(f"\n## {folder}\n")
        one_table(runs)
    if len(folders) > 1:
        summary(folders, all_runs)


if __name__ == "__main__":
    main(sys.argv[1:] or ["table1"])
