// poisson_backend.hpp: the operations the Poisson reconstruction's multigrid schedule (poisson.cpp) asks of
// a backend, one set of fields per level: the device one (field::DeviceRelaxer per level, kernels of
// mesh_poisson.cl and mesh_multigrid.cl) and its plain C++ twin (poisson_backend.cpp).
#pragma once

#include <memory>
#include <vector>

#include "field/field_grid.hpp"
#include "mesh/poisson.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::mesh {

class PoissonBackend {
 public:
  virtual ~PoissonBackend() = default;
  // Level l's splat (the device scatters the entries, the host splats the points), right-hand side and
  // keep; its field starts at 0. density: the weight sums, when asked.
  virtual void setup(int l, const field::GridSpec& g, const SplatEntries& e, const float* xyz, const float* normals,
                     size_t n, float lap_scale, float screen, std::vector<float>* density) = 0;
  virtual void relax(int l, int passes) = 0;
  virtual float relax_checked(int l) = 0;  // one pass; the largest change of chi
  virtual double residual_sq(int l) = 0;   // |r|^2 of level l's equation
  virtual double rhs_sq(int l) = 0;        // |b|^2 (b = anchor / keep)
  // Level l - 1's right-hand side becomes scale * R(r_l) and its field 0 (the correction equation).
  virtual void restrict_to_coarser(int l, float scale) = 0;
  // Level l's field (+)= the trilinear interpolation of level l - 1's.
  virtual void prolong_from_coarser(int l, bool add) = 0;
  virtual std::vector<float> result(int l) = 0;
  virtual void wait() {}  // until the device is idle (profiling)
};

std::unique_ptr<PoissonBackend> make_device_backend(Runtime& rt, int levels);
std::unique_ptr<PoissonBackend> make_host_backend(int levels);

}  // namespace skirt::mesh
