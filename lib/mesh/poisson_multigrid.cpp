// poisson_multigrid.cpp: the grid transfers of the Poisson reconstruction's multigrid: device launches of
// kernels/mesh_multigrid.cl (restriction of the residual, prolongation, squared norms) and their plain C++
// references, the nested grid chain.
#include <algorithm>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "mesh/poisson.hpp"
#include "mesh/poisson_device.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::mesh {
namespace {
constexpr int kRowsPerItem = 16;  // padded rows per work-item of the norm

bool nests(const field::GridSpec& coarse, const field::GridSpec& fine) {
  for (int k = 0; k < 3; ++k)
    if (fine.n[k] - 1 != 2 * (coarse.n[k] - 1)) return false;
  return true;
}

void require_nested(const field::GridSpec& coarse, const field::GridSpec& fine, const char* what) {
  require(nests(coarse, fine), ErrorCode::kInvalidSize,
          std::string(what) + ": the grids do not nest (fine cells must be twice the coarse ones per axis)");
}
}  // namespace

std::vector<field::GridSpec> poisson_grids(const field::GridSpec& fine, int levels) {
  std::vector<field::GridSpec> grids{fine};
  for (int l = 1; l < levels; ++l) {
    field::GridSpec c = grids.back();
    for (int k = 0; k < 3; ++k) {
      require((c.n[k] - 1) % 2 == 0 && c.n[k] >= 3, ErrorCode::kInvalidArgument,
              "poisson: the fine grid's cell counts are not multiples of 2^(levels - 1)");
      c.n[k] = (c.n[k] - 1) / 2 + 1;
    }
    grids.push_back(c);
  }
  std::reverse(grids.begin(), grids.end());
  return grids;
}

std::vector<float> restrict_residual_host(const field::GridSpec& fine, const std::vector<float>& upd,
                                          const std::vector<float>& keep_f, const field::GridSpec& coarse,
                                          const std::vector<float>& keep_c, float scale) {
  require_nested(coarse, fine, "restrict_residual_host");
  std::vector<float> out(coarse.voxels());
  const float w1[3] = {0.25f, 0.5f, 0.25f};
  for (int z = 0; z < coarse.n[2]; ++z)
    for (int y = 0; y < coarse.n[1]; ++y)
      for (int x = 0; x < coarse.n[0]; ++x) {
        float acc = 0.f, wsum = 0.f;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int fx = 2 * x + dx, fy = 2 * y + dy, fz = 2 * z + dz;
              if (fx < 0 || fy < 0 || fz < 0 || fx >= fine.n[0] || fy >= fine.n[1] || fz >= fine.n[2]) continue;
              const float w = w1[dx + 1] * w1[dy + 1] * w1[dz + 1];
              const size_t v = fine.index(fx, fy, fz);
              acc += w * upd[v] / keep_f[v];
              wsum += w;
            }
        const size_t c = coarse.index(x, y, z);
        out[c] = keep_c[c] * scale * acc / wsum;
      }
  return out;
}

void prolong_host(const field::GridSpec& coarse, const std::vector<float>& e_c, const field::GridSpec& fine,
                  std::vector<float>& chi_f, bool add) {
  require_nested(coarse, fine, "prolong_host");
  chi_f.resize(fine.voxels(), 0.f);
  for (int z = 0; z < fine.n[2]; ++z)
    for (int y = 0; y < fine.n[1]; ++y)
      for (int x = 0; x < fine.n[0]; ++x) {
        float v = 0.f;
        for (int c = 0; c < 8; ++c) {
          const int cx = (x >> 1) + ((c & 1) ? (x & 1) : 0), cy = (y >> 1) + ((c & 2) ? (y & 1) : 0),
                    cz = (z >> 1) + ((c & 4) ? (z & 1) : 0);
          v += 0.125f * e_c[coarse.index(cx, cy, cz)];
        }
        float& o = chi_f[fine.index(x, y, z)];
        o = add ? o + v : v;
      }
}

void restrict_residual_device(Runtime& rt, const field::GridSpec& fine, const Buffer& upd, const Buffer& keep_f,
                              const field::GridSpec& coarse, const Buffer& keep_c, float scale, Buffer& anchor_c) {
  require_nested(coarse, fine, "restrict_residual_device");
  cl_kernel k = rt.kernel("mesh_multigrid", "skirt_mesh_restrict");
  set_args(k, upd, keep_f, fine.n[0], fine.n[1], fine.n[2], keep_c, coarse.n[0], coarse.n[1], coarse.n[2], scale,
           anchor_c);
  launch3d(rt, k, {round_up(coarse.n[0] + 4, 16), round_up(coarse.n[1], 4), size_t(coarse.n[2])}, {16, 4, 1});
}

void prolong_device(Runtime& rt, const field::GridSpec& coarse, const Buffer& e_c, const field::GridSpec& fine,
                    Buffer& chi_f, bool add) {
  require_nested(coarse, fine, "prolong_device");
  cl_kernel k = rt.kernel("mesh_multigrid", "skirt_mesh_prolong");
  set_args(k, e_c, coarse.n[0], coarse.n[1], coarse.n[2], chi_f, fine.n[0], fine.n[1], fine.n[2], add ? 1 : 0);
  launch3d(rt, k, {round_up(fine.n[0] + 4, 16), round_up(fine.n[1], 4), size_t(fine.n[2])}, {16, 4, 1});
}

double sum_squares_device(Runtime& rt, const field::GridSpec& g, const Buffer& a, const Buffer& keep) {
  const int rows = g.n[1] * g.n[2];
  const size_t items = div_up(static_cast<size_t>(rows), kRowsPerItem);
  Buffer sums(rt, items * sizeof(float));
  cl_kernel k = rt.kernel("field_smooth", "skirt_field_padded_reduce");
  set_args(k, a, keep, g.n[0], rows, kRowsPerItem, 1, sums);  // op 1: sum (a / keep)^2
  launch1d(rt, k, items, 64);
  std::vector<float> s(items);
  sums.read(rt, s.data(), items * sizeof(float));
  double total = 0.0;
  for (float x : s) total += x;
  return total;
}

}  // namespace skirt::mesh
