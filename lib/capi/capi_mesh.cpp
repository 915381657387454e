// capi_mesh.cpp: meshes from oriented points through the C API (mesh::poisson_reconstruct), their
// accessors and files.
#include <cstddef>
#include <cstring>
#include <vector>

#include "body/mesh_normals.hpp"
#include "capi_internal.hpp"
#include "mesh/mesh_file.hpp"
#include "mesh/poisson.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/mesh_renderer.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

struct skirt_mesh {
  skirt::body::TriMesh mesh;
  std::vector<float> normals;
};

namespace {
const skirt_mesh& live(const skirt_mesh* m) {
  if (!m) skirt::fail(ErrorCode::kInvalidArgument, "mesh handle is NULL");
  return *m;
}
}  // namespace

extern "C" {

SKIRT_API void skirt_mesh_options_init(skirt_mesh_options* o) {
  if (!zero_init(o)) return;
  const skirt::mesh::PoissonConfig d;
  o->cell = d.cell;
  o->resolution = d.resolution;
  o->screening = d.screening;
  o->trim = d.trim;
}

SKIRT_API skirt_status skirt_points_to_mesh(skirt_context* ctx, const float* points, const float* normals, size_t count,
                                            const skirt_mesh_options* o, skirt_mesh** out) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need(out, "mesh");
    *out = nullptr;
    need(points, "points");
    skirt::mesh::PoissonConfig cfg;
    if (o) {
      check_struct(o->struct_size, sizeof(skirt_mesh_options), "skirt_mesh_options");
      cfg.cell = o->cell;
      cfg.resolution = o->resolution;
      cfg.screening = o->screening;
      cfg.trim = o->trim;
    }
    auto m = std::make_unique<skirt_mesh>();
    m->mesh = skirt::mesh::poisson_reconstruct(*ctx->rt, points, normals, count, cfg);
    skirt::body::compute_vertex_normals(m->mesh.v, m->mesh.f, m->normals);
    *out = m.release();
  });
}

SKIRT_API void skirt_mesh_destroy(skirt_mesh* m) { delete m; }

SKIRT_API skirt_status skirt_mesh_size(const skirt_mesh* m, size_t* vertices, size_t* faces) {
  return guard(nullptr, [&] {
    const skirt_mesh& x = live(m);
    if (vertices) *vertices = x.mesh.v.size() / 3;
    if (faces) *faces = x.mesh.f.size() / 3;
  });
}

SKIRT_API skirt_status skirt_mesh_vertices(const skirt_mesh* m, float* positions, float* normals, size_t capacity) {
  return guard(nullptr, [&] {
    const skirt_mesh& x = live(m);
    need_capacity(capacity, x.mesh.v.size(), "skirt_mesh_vertices: buffers hold");
    if (positions) std::memcpy(positions, x.mesh.v.data(), x.mesh.v.size() * sizeof(float));
    if (normals) std::memcpy(normals, x.normals.data(), x.normals.size() * sizeof(float));
  });
}

SKIRT_API skirt_status skirt_mesh_faces(const skirt_mesh* m, int32_t* indices, size_t capacity) {
  return guard(nullptr, [&] {
    const skirt_mesh& x = live(m);
    need(indices, "indices");
    need_capacity(capacity, x.mesh.f.size(), "skirt_mesh_faces: indices hold", "entries");
    for (size_t i = 0; i < x.mesh.f.size(); ++i) indices[i] = x.mesh.f[i];
  });
}

SKIRT_API skirt_status skirt_mesh_write(const skirt_mesh* m, const char* path) {
  return guard(nullptr, [&] {
    const skirt_mesh& x = live(m);
    need(path, "path");
    skirt::mesh::write_mesh(path, x.mesh, x.normals);
  });
}

SKIRT_API skirt_status skirt_mesh_render_png(const skirt_mesh* m, const skirt_render_options* o, const char* path) {
  return guard(nullptr, [&] {
    const skirt_mesh& x = live(m);
    need(path, "path");
    if (x.mesh.v.empty()) skirt::fail(ErrorCode::kInvalidSize, "the mesh has no vertices to render");
    int w = 512, h = 512;
    float yaw = 0;
    bool lambert = false;
    if (o) {
      check_struct(o->struct_size, offsetof(skirt_render_options, local_spacing), "skirt_render_options");
      w = o->width, h = o->height, yaw = o->yaw_degrees, lambert = o->lambert != 0;
    }
    if (w < 8 || h < 8 || w > 8192 || h > 8192)
      skirt::fail(ErrorCode::kInvalidArgument, "image size must be in [8, 8192]");
    const auto cam = skirt::render::frame_points(x.mesh.v, yaw, w, h);
    skirt::render::RenderOptions ro;
    ro.shading = lambert ? skirt::render::RenderOptions::kLambert : skirt::render::RenderOptions::kNormalColor;
    skirt::render::save_png(path, skirt::render::render_mesh(x.mesh.v, x.mesh.f, x.normals, cam, ro));
  });
}

}  // extern "C"
