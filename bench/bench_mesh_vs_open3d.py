#!/usr/bin/env python3
"""bench_mesh_vs_open3d.py: skirt's screened Poisson reconstruction against Open3D's
create_from_point_cloud_poisson on the same clouds, in one run.

Usage: bench_mesh_vs_open3d.py DATASET_FRAME.ply BENCH_MESH_BINARY OUT_DIR [--subset N] [--runs R]
       [--cells 0.004,0.005] [--depths 8,9]

Clouds: the given scan frame (points with outward normals, e.g. a `skirt synth --outfit long_dress`
frame) and a random subset of N of its points (default 10000: the density of a sparse prediction).
Each cloud is reconstructed R times (default 3), the methods interleaved so that a change of machine load
hits all of them: skirt (bench_mesh, one timed call per cell after an untimed warm-up; default 4 and 5 mm
cells, skirt's other defaults) and Open3D (depth 8 and 9, its defaults otherwise: width 0, scale 1.1,
linear_fit off, all threads); the table gives the median wall time. Then, for every mesh, the distances
to the ground-truth scan points (always the full frame), in mm:
  scan -> mesh: each scan point's distance to the mesh surface (Open3D RaycastingScene, exact),
  mesh -> scan: each mesh vertex's distance to the nearest scan point,
  mesh (area) -> scan: the same for 200,000 points sampled uniformly on the mesh's area (vertices follow
    the tessellation: an adaptive one puts few of them where the surface is made up between samples),
mean and 90th percentile of each, and the symmetric mean (scan -> mesh + mesh vertex -> scan) / 2.
Needs open3d and numpy (bench/mesh_venv.sh). Writes OUT_DIR/bench_mesh_vs_open3d.json and prints a
Markdown table.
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


def distances(mesh, scan_pts, area_samples=200000):
    t = o3d.t.geometry.TriangleMesh.from_legacy(mesh)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(t)
    s2m = scene.compute_distance(o3d.core.Tensor(scan_pts.astype(np.float32))).numpy()
    scan = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scan_pts))
    m2s = np.asarray(o3d.geometry.PointCloud(mesh.vertices).compute_point_cloud_distance(scan))
    o3d.utility.random.seed(1)
    area = np.asarray(mesh.sample_points_uniformly(number_of_points=area_samples).compute_point_cloud_distance(scan))
    mm = lambda x: 1e3 * float(x)
    return {"scan_to_mesh_mm": mm(s2m.mean()), "scan_to_mesh_p90_mm": mm(np.percentile(s2m, 90)),
            "mesh_to_scan_mm": mm(m2s.mean()), "mesh_to_scan_p90_mm": mm(np.percentile(m2s, 90)),
            "area_to_scan_mm": mm(area.mean()), "area_to_scan_p90_mm": mm(np.percentile(area, 90)),
            "symmetric_mm": 0.5 * (mm(s2m.mean()) + mm(m2s.mean()))}


def watertight(mesh):
    # Every edge in exactly two faces and manifold vertices (Open3D's is_watertight also tests for
    # self-intersections, all pairs of faces: minutes on a 500k-face mesh).
    return bool(mesh.is_edge_manifold(allow_boundary_edges=False) and mesh.is_vertex_manifold())


def run_skirt(binary, ply, out_dir, cell):
    """One timed call of bench_mesh at `cell` (metres): (seconds, mesh, counters)."""
    env = dict(os.environ, SKIRT_BENCH_MESH_PLY=ply, SKIRT_BENCH_MESH_OUT=out_dir, SKIRT_BENCH_MESH_CELLS=str(cell))
    res = subprocess.run([binary, "--benchmark_format=json", "--benchmark_min_time=0"], env=env, check=True,
                         capture_output=True, text=True)
    b = json.loads(res.stdout)["benchmarks"][0]
    mesh = o3d.io.read_triangle_mesh(os.path.join(out_dir, f"mesh_{cell * 1000:g}mm.ply"))
    keep = ("fine_voxels", "levels", "fine_cycles", "fine_residual", "sort_s", "inputs_s", "relax_s", "transfer_s",
            "read_s", "marching_s")
    return b["real_time"] / 1e3, mesh, {k: b[k] for k in keep if k in b}


def run_open3d(pc, depth):
    t0 = time.perf_counter()
    mesh, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pc, depth=depth)
    return time.perf_counter() - t0, mesh


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    frame, binary, out = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
    subset = int(arg("--subset", "10000"))
    runs = int(arg("--runs", "3"))
    cells = [float(c) for c in arg("--cells", "0.004,0.005").split(",")]
    depths = [int(d) for d in arg("--depths", "8,9").split(",")]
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
        times, meshes, extra = {}, {}, {}
        for r in range(runs):
            for c in cells:
                label = f"skirt, {c * 1000:g} mm cells"
                secs, meshes[label], extra[label] = run_skirt(binary, path, cdir, c)
                times.setdefault(label, []).append(secs)
            for d in depths:
                label = f"Open3D {o3d.__version__}, depth {d}"
                secs, meshes[label] = run_open3d(pc, d)
                times.setdefault(label, []).append(secs)
            print(f"{name}, run {r + 1}/{runs}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in times.items()),
                  file=sys.stderr, flush=True)
        for label, mesh in meshes.items():
            row = {"cloud": name, "method": label, "seconds": float(np.median(times[label])),
                   "seconds_runs": times[label], "vertices": len(mesh.vertices), "faces": len(mesh.triangles),
                   "watertight": watertight(mesh)}
            row.update(distances(mesh, scan_pts))
            if label in extra:
                row["skirt"] = extra[label]
            results.append(row)
    with open(os.path.join(out, "bench_mesh_vs_open3d.json"), "w") as f:
        json.dump({"open3d": o3d.__version__, "threads": os.cpu_count(), "runs": runs, "results": results}, f,
                  indent=1)
    print(f"Median of {runs} runs (wall time); distances to the full scan in mm.\n")
    print("| cloud | method | time (s) | faces | scan->mesh mean | p90 | mesh vertex->scan mean | p90 | "
          "symmetric | mesh area->scan mean | p90 | watertight |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        print(f"| {r['cloud']} | {r['method']} | {r['seconds']:.2f} | {r['faces']} | {r['scan_to_mesh_mm']:.3f} | "
              f"{r['scan_to_mesh_p90_mm']:.3f} | {r['mesh_to_scan_mm']:.2f} | {r['mesh_to_scan_p90_mm']:.2f} | "
              f"{r['symmetric_mm']:.3f} | {r['area_to_scan_mm']:.2f} | {r['area_to_scan_p90_mm']:.2f} | "
              f"{'yes' if r['watertight'] else 'no'} |")


if __name__ == "__main__":
    main()
