// poisson_backend.cpp: the two PoissonBackends, on the device (one field::DeviceRelaxer per level, the
// transfers of poisson_multigrid.cpp) and in plain C++ (field::relax_pass_host and the transfers' references).
#include "mesh/poisson_backend.hpp"

#include "field/smoother.hpp"
#include "field/smoother_device.hpp"
#include "mesh/poisson_device.hpp"
#include "runtime/runtime.hpp"

namespace skirt::mesh {
namespace {

class DeviceBackend final : public PoissonBackend {
 public:
  DeviceBackend(Runtime& rt, int levels) : rt_(rt), lv_(levels) {}
  void setup(int l, const field::GridSpec& g, const SplatEntries& e, const float*, const float*, size_t,
             float lap_scale, float screen, std::vector<float>* density) override {
    Buffer splat = splat_device_buffer(rt_, g, e);
    Buffer anchor, keep;
    poisson_rhs_device(rt_, g, splat, lap_scale, screen, anchor, keep);
    lv_[l] = std::make_unique<field::DeviceRelaxer>(rt_, 1);
    lv_[l]->begin_device(g, std::move(anchor), std::move(keep), {});
    if (density) {
      density->resize(g.voxels());
      splat.read(rt_, density->data(), g.voxels() * sizeof(float), 3 * g.voxels() * sizeof(float));
    }
  }
  void relax(int l, int passes) override {
    for (int p = 0; p < passes; ++p) lv_[l]->relax_async();
  }
  float relax_checked(int l) override { return lv_[l]->pass(); }
  double residual_sq(int l) override {
    return sum_squares_device(rt_, lv_[l]->grid(), lv_[l]->update(), lv_[l]->keep());
  }
  double rhs_sq(int l) override { return sum_squares_device(rt_, lv_[l]->grid(), lv_[l]->anchor(), lv_[l]->keep()); }
  void restrict_to_coarser(int l, float scale) override {
    field::DeviceRelaxer &f = *lv_[l], &c = *lv_[l - 1];
    restrict_residual_device(rt_, f.grid(), f.update(), f.keep(), c.grid(), c.keep(), scale, c.anchor());
    c.field().fill(rt_, 0.f);
  }
  void prolong_from_coarser(int l, bool add) override {
    prolong_device(rt_, lv_[l - 1]->grid(), lv_[l - 1]->field(), lv_[l]->grid(), lv_[l]->field(), add);
  }
  std::vector<float> result(int l) override { return lv_[l]->result(); }
  void wait() override { rt_.finish(); }

 private:
  Runtime& rt_;
  std::vector<std::unique_ptr<field::DeviceRelaxer>> lv_;
};

class HostBackend final : public PoissonBackend {
 public:
  explicit HostBackend(int levels) : lv_(levels) {}
  void setup(int l, const field::GridSpec& g, const SplatEntries&, const float* xyz, const float* normals, size_t n,
             float lap_scale, float screen, std::vector<float>* density) override {
    Level& v = lv_[l];
    v.g = g;
    const std::vector<float> splat = splat_host(g, xyz, normals, n);
    poisson_rhs_host(g, splat, lap_scale, screen, v.anchor, v.keep);
    v.chi.assign(g.voxels(), 0.f);
    if (density) density->assign(splat.begin() + 3 * g.voxels(), splat.end());
  }
  void relax(int l, int passes) override {
    for (int p = 0; p < passes; ++p) relax_checked(l);
  }
  float relax_checked(int l) override {
    Level& v = lv_[l];
    const float d = field::relax_pass_host(v.g, 1, v.chi, v.anchor, v.keep, tmp_);
    v.chi.swap(tmp_);
    return d;
  }
  double residual_sq(int l) override {
    const std::vector<float>& u = update(l);
    double s = 0.0;
    for (size_t i = 0; i < u.size(); ++i) s += double(u[i] / lv_[l].keep[i]) * (u[i] / lv_[l].keep[i]);
    return s;
  }
  double rhs_sq(int l) override {
    const Level& v = lv_[l];
    double s = 0.0;
    for (size_t i = 0; i < v.anchor.size(); ++i) s += double(v.anchor[i] / v.keep[i]) * (v.anchor[i] / v.keep[i]);
    return s;
  }
  void restrict_to_coarser(int l, float scale) override {
    Level &f = lv_[l], &c = lv_[l - 1];
    c.anchor = restrict_residual_host(f.g, update(l), f.keep, c.g, c.keep, scale);
    c.chi.assign(c.g.voxels(), 0.f);
  }
  void prolong_from_coarser(int l, bool add) override {
    prolong_host(lv_[l - 1].g, lv_[l - 1].chi, lv_[l].g, lv_[l].chi, add);
  }
  std::vector<float> result(int l) override { return lv_[l].chi; }

 private:
  struct Level {
    field::GridSpec g;
    std::vector<float> chi, anchor, keep;
  };
  // keep * mean124(chi) + anchor - chi, in tmp_.
  const std::vector<float>& update(int l) {
    Level& v = lv_[l];
    field::relax_pass_host(v.g, 1, v.chi, v.anchor, v.keep, tmp_);
    for (size_t i = 0; i < tmp_.size(); ++i) tmp_[i] -= v.chi[i];
    return tmp_;
  }
  std::vector<Level> lv_;
  std::vector<float> tmp_;
};

}  // namespace

std::unique_ptr<PoissonBackend> make_device_backend(Runtime& rt, int levels) {
  return std::make_unique<DeviceBackend>(rt, levels);
}
std::unique_ptr<PoissonBackend> make_host_backend(int levels) { return std::make_unique<HostBackend>(levels); }

}  // namespace skirt::mesh
