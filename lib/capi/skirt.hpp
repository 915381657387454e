// skirt.hpp: the header-only C++ wrapper over the C API (skirt.h). RAII handles (move-only), and
// skirt::Error exceptions carrying the status and the context's message. Uses only the public C API.
#pragma once

#ifndef __cplusplus
#error "skirt.hpp is C++; C programs include skirt.h"
#endif

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "skirt.h"

namespace skirt {

// Thrown by every wrapper call whose C function did not return SKIRT_OK.
class ApiError : public std::runtime_error {
 public:
  ApiError(skirt_status s, const std::string& message) : std::runtime_error(message), status_(s) {}
  skirt_status status() const noexcept { return status_; }

 private:
  skirt_status status_;
};

namespace detail {
// Throws when s != SKIRT_OK, with the message from `last_error` (evaluated only after the call).
template <class F>
inline void check_with(skirt_status s, F last_error) {
  if (s != SKIRT_OK) {
    const char* m = last_error();
    throw ApiError(s, m && *m ? m : skirt_status_string(s));
  }
}
inline void check(skirt_status s) {
  check_with(s, [] { return skirt_last_error(); });
}
}  // namespace detail

inline std::string version() { return skirt_version_string(); }

inline std::vector<skirt_device_info> devices() {
  size_t n = 0;
  detail::check(skirt_device_count(&n));
  std::vector<skirt_device_info> out(n);
  for (size_t i = 0; i < n; ++i) {
    skirt_device_info_init(&out[i]);
    detail::check(skirt_device_get(i, &out[i]));
  }
  return out;
}

// Options with their defaults already set (the struct_size is filled in).
struct ContextOptions : skirt_context_options {
  ContextOptions() { skirt_context_options_init(this); }
};

class Context {
 public:
  explicit Context(const ContextOptions& o = ContextOptions()) {
    detail::check(skirt_context_create(&o, &ctx_));
  }
  // Borrows a host application's cl_context / cl_command_queue (both retained by skirt).
  Context(void* cl_context, void* cl_queue, const ContextOptions& o = ContextOptions()) {
    detail::check(skirt_context_create_from_cl(cl_context, cl_queue, &o, &ctx_));
  }
  ~Context() { skirt_context_destroy(ctx_); }
  Context(Context&& o) noexcept : ctx_(std::exchange(o.ctx_, nullptr)) {}
  Context& operator=(Context&& o) noexcept {
    if (this != &o) {
      skirt_context_destroy(ctx_);
      ctx_ = std::exchange(o.ctx_, nullptr);
    }
    return *this;
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  skirt_context* get() const { return ctx_; }
  // Throws ApiError with this context's last message when s != SKIRT_OK.
  void check(skirt_status s) const {
    detail::check_with(s, [this] { return skirt_context_last_error(ctx_); });
  }

  skirt_device_info device() const {
    skirt_device_info i;
    skirt_device_info_init(&i);
    check(skirt_context_device_info(ctx_, &i));
    return i;
  }
  std::string info_json() const {
    size_t need = 0;
    check(skirt_context_info_json(ctx_, nullptr, 0, &need));
    std::string s(need, '\0');
    check(skirt_context_info_json(ctx_, s.data(), s.size(), &need));
    s.resize(need - 1);
    return s;
  }
  void warmup() { check(skirt_context_warmup(ctx_)); }
  skirt_gemm_report gemm_selftest(uint64_t m = 0, uint64_t n = 0, uint64_t k = 0, int repeats = 5) {
    skirt_gemm_report r;
    skirt_gemm_report_init(&r);
    check(skirt_context_gemm_selftest(ctx_, m, n, k, repeats, &r));
    return r;
  }
  void tune(const skirt_tune_options& o) { check(skirt_context_tune(ctx_, &o)); }

 private:
  skirt_context* ctx_ = nullptr;
};

}  // namespace skirt
