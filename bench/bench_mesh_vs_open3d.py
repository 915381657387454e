#!/usr/bin/env python3
"""bench_mesh_vs_open3d.py: skirt's screened Poisson reconstruction against Open3D's
create_from_point_cloud_poisson on the same clouds, in one run.

Usage: bench_mesh_vs_open3d.py DATASET_FRAME.ply BENCH_MESH_BINARY OUT_DIR [--subset N]

Clouds: the given scan frame (points with outward normals, e.g. a `skirt synth --outfit long_dress`
frame) and a random subset of N of its points (default 10000: the density of a sparse prediction).
For each cloud: skirt (bench_mesh, Google Benchmark JSON, at 5 and 7.5 mm cells) and Open3D (depth 8
and 9, its defaults otherwise: width 0, scale 1.1, linear_fit off, all threads), each timed; then for
every mesh the distances to the ground-truth scan points (always the full frame):
  scan -> mesh: each scan point's distance to the mesh surface (Open3D RaycastingScene, exact),
  mesh -> scan: 100,000 points sampled uniformly on the mesh, each one's distance to the nearest scan point,
and their mean (the symmetric distance), in mm. Needs open3d and numpy (bench/mesh_venv.sh).
Writes OUT_DIR/bench_mesh_vs_open3d.json and prints a Markdown table.
"""
import json
import os
import subprocess
import sys
import time

import numpy as np
import open3d as o3d


def read_cloud(path):
    pc = o3d.io.read_point_cloud(path)
    if not pc.has_normals():
        sys.exit(f"{path}: no normals")
    return pc


def distances(mesh, scan_pts):
    """Distances in mm between a mesh and the ground-truth scan points, both ways:
    scan -> mesh: each scan point's distance to the mesh surface (RaycastingScene, exact);
    mesh -> scan: each mesh vertex's distance to the nearest scan point (KD-tree).
    Returns mean and 90th percentile of each, and their symmetric mean."""
    t = o3d.t.geometry.TriangleMesh.from_legacy(mesh)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(t)
    s2m = scene.compute_distance(o3d.core.Tensor(scan_pts.astype(np.float32))).numpy()
    scan = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scan_pts))
    verts = o3d.geometry.PointCloud(mesh.vertices)
    m2s = np.asarray(verts.compute_point_cloud_distance(scan))
    return {"scan_to_mesh_mm": 1e3 * float(s2m.mean()), "scan_to_mesh_p90_mm": 1e3 * float(np.percentile(s2m, 90)),
            "mesh_to_scan_mm": 1e3 * float(m2s.mean()), "mesh_to_scan_p90_mm": 1e3 * float(np.percentile(m2s, 90)),
            "symmetric_mm": 0.5e3 * float(s2m.mean() + m2s.mean())}


def watertight(mesh):
    return bool(mesh.is_edge_manifold(allow_boundary_edges=False) and mesh.is_watertight())


def run_skirt(binary, ply, out_dir, cells):
    env = dict(os.environ, SKIRT_BENCH_MESH_PLY=ply, SKIRT_BENCH_MESH_OUT=out_dir,
               SKIRT_BENCH_MESH_CELLS=",".join(str(c) for c in cells))
    res = subprocess.run([binary, "--benchmark_format=json", "--benchmark_repetitions=3",
                          "--benchmark_report_aggregates_only=true"], env=env, check=True, capture_output=True,
                         text=True)
    js = json.loads(res.stdout)
    with open(os.path.join(out_dir, "bench_mesh.json"), "w") as f:
        f.write(res.stdout)
    rows = []
    for c in cells:
        tag = f"cell_mm:{str(c * 1000)[:4]}"
        med = [b for b in js["benchmarks"] if tag in b["name"] and b.get("aggregate_name") == "median"]
        if not med:
            med = [b for b in js["benchmarks"] if tag in b["name"]]
        b = med[0]
        mesh = o3d.io.read_triangle_mesh(os.path.join(out_dir, f"mesh_{c * 1000:g}mm.ply"))
        rows.append((f"skirt, {c * 1000:g} mm cells", b["real_time"] / 1e3, mesh))
    return rows


def run_open3d(pc, depths, reps=3):
    rows = []
    for d in depths:
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            mesh, dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pc, depth=d)
            times.append(time.perf_counter() - t0)
        rows.append((f"Open3D {o3d.__version__}, depth {d}", float(np.median(times)), mesh))
    return rows


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    frame, binary, out = sys.argv[1], sys.argv[2], sys.argv[3]
    subset = int(sys.argv[sys.argv.index("--subset") + 1]) if "--subset" in sys.argv else 10000
    os.makedirs(out, exist_ok=True)
    full = read_cloud(frame)
    scan_pts = np.asarray(full.points)
    rng = np.random.default_rng(7)
    idx = np.sort(rng.choice(len(scan_pts), size=min(subset, len(scan_pts)), replace=False))
    sub = full.select_by_index(idx.tolist())
    sub_path = os.path.join(out, f"subset_{len(idx)}.ply")
    o3d.io.write_point_cloud(sub_path, sub)
    results = []
    for name, pc, path in [(f"scan frame ({len(scan_pts)} points)", full, os.path.abspath(frame)),
                           (f"subset ({len(idx)} points)", sub, os.path.abspath(sub_path))]:
        cdir = os.path.join(out, "full" if pc is full else "subset")
        os.makedirs(cdir, exist_ok=True)
        rows = run_skirt(os.path.abspath(binary), path, cdir, [0.005, 0.0075]) + run_open3d(pc, [8, 9])
        for label, secs, mesh in rows:
            s2m, m2s, p99 = distances(mesh, scan_pts)
            results.append({"cloud": name, "method": label, "seconds": secs, "vertices": len(mesh.vertices),
                            "faces": len(mesh.triangles), "scan_to_mesh_mm": s2m, "mesh_to_scan_mm": m2s,
                            "symmetric_mm": 0.5 * (s2m + m2s), "scan_to_mesh_p99_mm": p99,
                            "watertight": watertight(mesh)})
    with open(os.path.join(out, "bench_mesh_vs_open3d.json"), "w") as f:
        json.dump({"open3d": o3d.__version__, "threads": os.cpu_count(), "results": results}, f, indent=1)
    print("| cloud | method | time (s) | faces | scan->mesh (mm) | mesh->scan (mm) | symmetric (mm) | "
          "scan->mesh p99 (mm) | watertight |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        print(f"| {r['cloud']} | {r['method']} | {r['seconds']:.2f} | {r['faces']} | {r['scan_to_mesh_mm']:.2f} | "
              f"{r['mesh_to_scan_mm']:.2f} | {r['symmetric_mm']:.2f} | {r['scan_to_mesh_p99_mm']:.2f} | "
              f"{'yes' if r['watertight'] else 'no'} |")


if __name__ == "__main__":
    main()
