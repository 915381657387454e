#!/usr/bin/env python3
"""table1_join.py: joins the metrics.json files `skirt demo` writes (one folder per outfit under the
given folder) into the paper's Table 1 layout, as Markdown on stdout: CD (x1e-4 m^2), NML (x1e-1) and
point uniformity (kNN radius mean / std, mm) per outfit and method, the best CD and NML in bold, and
SkiRT's CD against POP's."""
import json
import pathlib
import sys

ORDER = ["pop", "pop_up", "ablation_a", "ablation_b", "ablation_c", "skirt"]
LABEL = {"pop": "POP", "pop_up": "POP + adpt. up.", "ablation_a": "(a) POP + adaptive rgl.",
         "ablation_b": "(b) POP + field weights", "ablation_c": "(c) POP + predicted weights",
         "skirt": "SkiRT (full)"}


def main(folder):
    runs = sorted(pathlib.Path(folder).glob("*/metrics.json"))
    if not runs:
        sys.exit(f"table1_join: no */metrics.json under {folder}")
    print("| outfit | method | CD (x1e-4 m^2) | NML (x1e-1) | kNN radius mean (mm) | radius std (mm) | training (s) |")
    print("|---|---|---|---|---|---|---|")
    notes = []
    for path in runs:
        run = json.loads(path.read_text())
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
            print(f"| {run['outfit']} | {LABEL[key]} | {cd} | {nml} | {m['radius_mean'] * 1e3:.1f} | "
                  f"{m['radius_std'] * 1e3:.1f} | {m['train_seconds']:.0f} |")
        if "skirt" in rows and "pop" in rows:
            d = 100 * (rows["skirt"]["cd"] / rows["pop"]["cd"] - 1)
            notes.append(f"{run['outfit']}: SkiRT's CD is {abs(d):.1f} % {'below' if d < 0 else 'above'} POP's "
                         f"({run['train_frames']} train / {run['test_frames']} test frames)")
    print()
    for n in notes:
        print(f"- {n}")
    print("\nBold: the best CD and NML per outfit among the trained methods (POP + adpt. up. is the "
          "post-process, shown for its uniformity). Device: " + run["device"] + ".")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "table1")
