// cmd_mesh.cpp: `skirt mesh`: a mesh from an oriented point cloud (PLY with normals) by screened
// Poisson reconstruction on the device, written as PLY or OBJ; and the mesh options `animate --mesh` shares.
#include <chrono>
#include <cstdio>

#include "commands.hpp"

namespace cli {

void MeshFlags::add(CLI::App& app, bool with_switch) {
  if (with_switch)
    app.add_flag("--mesh", enabled, "also write a mesh per frame (screened Poisson), frame_XXXX_mesh.ply");
  app.add_option("--mesh-cell", options.cell, "mesh grid spacing in metres (default 0.004)")
      ->check(CLI::Range(1e-5, 10.0));
  app.add_option("--mesh-resolution", options.resolution, "cells along the longest side instead of --mesh-cell")
      ->check(CLI::Range(0, 4096));
  app.add_option("--mesh-screening", options.screening, "screening weight (default 64; 0: plain Poisson)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--mesh-trim", options.trim, "drop faces where the sample density < trim * median (0: watertight)")
      ->check(CLI::Range(0.0, 0.999));
}

void add_mesh(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("mesh", "a mesh from a point cloud with normals (screened Poisson reconstruction)");
  static DeviceFlags flags;
  static MeshFlags mesh;
  static std::string in, out;
  flags.add(*app);
  app->add_option("input", in, "PLY point cloud with normals (nx ny nz), pointing outward")->required();
  app->add_option("output", out, "mesh file: .ply (binary) or .obj")->required();
  mesh.add(*app, false);
  app->callback([&run] {
    run = [] {
      std::vector<float> pts, nrm;
      skirt::read_ply(in, pts, nrm);
      if (nrm.empty()) throw std::runtime_error(in + " has no normals (nx ny nz): a mesh needs oriented points");
      skirt::Context ctx(flags.options());
      const auto t0 = std::chrono::steady_clock::now();
      const auto m = skirt::Mesh::from_points(ctx, pts, nrm, mesh.options);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      m.write(out);
      std::printf("wrote %s (%zu vertices, %zu faces from %zu points in %.2f s)\n", out.c_str(), m.num_vertices(),
                  m.faces().size() / 3, pts.size() / 3, s);
      return 0;
    };
  });
}

}  // namespace cli
