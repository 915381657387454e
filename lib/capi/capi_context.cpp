// capi_context.cpp: contexts (own or borrowed OpenCL objects), their info, warm-up, GEMM self-test
// and tuning through the C API.
#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>

#include "capi_internal.hpp"
#include "runtime/embedded_kernels.hpp"
#include "runtime/gemm_selftest.hpp"
#include "runtime/program_cache.hpp"
#include "runtime/tuner.hpp"
#include "runtime/tuning.hpp"

using namespace skirt::capi;

namespace {

skirt::DeviceSelector selector_from(const skirt_context_options* o) {
  skirt::DeviceSelector s;
  if (!o) return s;
  check_struct(o->struct_size, sizeof(skirt_context_options), "skirt_context_options");
  if (o->platform_index < -1 || o->device_index < -1)
    skirt::fail(skirt::ErrorCode::kInvalidArgument,
                "skirt_context_options: platform_index and device_index must be -1 (any) or an index >= 0 (got " +
                    std::to_string(o->platform_index) + ", " + std::to_string(o->device_index) + ")");
  s.platform_index = o->platform_index;
  s.device_index = o->device_index;
  if (o->device_name) s.name_substring = o->device_name;
  const int32_t type = enum_int(o->device_type);
  switch (type) {
    case SKIRT_DEVICE_ANY:
      break;
    case SKIRT_DEVICE_GPU:
      s.type = CL_DEVICE_TYPE_GPU;
      break;
    case SKIRT_DEVICE_CPU:
      s.type = CL_DEVICE_TYPE_CPU;
      break;
    case SKIRT_DEVICE_ACCELERATOR:
      s.type = CL_DEVICE_TYPE_ACCELERATOR;
      break;
    default:
      skirt::fail(skirt::ErrorCode::kInvalidArgument,
                  "skirt_context_options.device_type: unknown value " + std::to_string(type));
  }
  s.use_environment = o->use_environment != 0;
  return s;
}

skirt::RuntimeOptions runtime_options_from(const skirt_context_options* o) {
  skirt::RuntimeOptions r;
  if (o && o->cache_dir) r.cache_dir = o->cache_dir;
  if (o) r.profiling = o->profiling != 0;
  return r;
}

// Refuses a GEMM shape whose matrices (floats) do not fit one device allocation, before anything is
// allocated; the products are formed in double so that huge dimensions cannot wrap.
void check_gemm_shape(const skirt::Runtime& rt, uint64_t m, uint64_t n, uint64_t k, const char* what) {
  const double limit = double(rt.info().max_alloc_bytes);
  const double largest = 4.0 * std::max({double(m) * double(k), double(k) * double(n), double(m) * double(n)});
  if (largest > limit)
    skirt::fail(skirt::ErrorCode::kInvalidSize,
                std::string(what) + ": shape " + std::to_string(m) + " x " + std::to_string(n) + " x " +
                    std::to_string(k) + " is too large: a matrix needs " + std::to_string(largest) +
                    " bytes, the device allocates at most " + std::to_string(rt.info().max_alloc_bytes));
}

}  // namespace

extern "C" {

SKIRT_API void skirt_context_options_init(skirt_context_options* o) {
  if (!zero_init(o)) return;
  o->platform_index = -1;
  o->device_index = -1;
  o->device_type = SKIRT_DEVICE_ANY;
  o->use_environment = 1;
}

SKIRT_API skirt_status skirt_context_create(const skirt_context_options* options, skirt_context** out) {
  return guard(nullptr, [&] {
    need(out, "out");
    *out = nullptr;
    auto ctx = std::make_unique<skirt_context>();
    ctx->rt = skirt::Runtime::create(selector_from(options), runtime_options_from(options));
    *out = ctx.release();
  });
}

SKIRT_API skirt_status skirt_context_create_from_cl(void* cl_ctx, void* cl_queue, const skirt_context_options* options,
                                                    skirt_context** out) {
  return guard(nullptr, [&] {
    need(out, "out");
    *out = nullptr;
    need(cl_ctx, "cl_context");
    need(cl_queue, "cl_command_queue");
    if (options) check_struct(options->struct_size, sizeof(skirt_context_options), "skirt_context_options");
    auto ctx = std::make_unique<skirt_context>();
    ctx->rt = skirt::Runtime::wrap(static_cast<cl_context>(cl_ctx), static_cast<cl_command_queue>(cl_queue),
                                   runtime_options_from(options));
    *out = ctx.release();
  });
}

SKIRT_API void skirt_context_destroy(skirt_context* ctx) {
  try {
    delete ctx;
  } catch (...) {
    // Destruction never throws across the boundary; OpenCL release failures are ignored.
  }
}

SKIRT_API const char* skirt_context_last_error(const skirt_context* ctx) {
  return ctx ? ctx->last_error.c_str() : "context handle is NULL";
}

SKIRT_API skirt_status skirt_context_device_info(skirt_context* ctx, skirt_device_info* info) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need(info, "info");
    fill_device_info(ctx->rt->info(), info);
  });
}

SKIRT_API skirt_status skirt_context_cl_handles(skirt_context* ctx, void** cl_ctx, void** cl_queue) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need(cl_ctx, "cl_context");
    need(cl_queue, "cl_command_queue");
    *cl_ctx = ctx->rt->context();
    *cl_queue = ctx->rt->queue();
  });
}

SKIRT_API skirt_status skirt_context_info_json(skirt_context* ctx, char* buf, size_t capacity, size_t* needed) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    if (capacity > 0) need(buf, "buf");
    const auto& rt = *ctx->rt;
    const auto& d = rt.info();
    nlohmann::json j;
    j["skirt_version"] = SKIRT_VERSION_STRING;
    j["device"] = {{"platform_index", d.platform_index},
                   {"device_index", d.device_index},
                   {"platform", d.platform_name},
                   {"platform_version", d.platform_version},
                   {"name", d.device_name},
                   {"vendor", d.device_vendor},
                   {"type", d.type_name()},
                   {"version", d.device_version},
                   {"driver", d.driver_version},
                   {"opencl_c", d.opencl_c_version},
                   {"compute_units", d.compute_units},
                   {"global_mem_mib", d.global_mem_bytes >> 20},
                   {"max_work_group", d.max_work_group_size},
                   {"fp64", d.fp64}};
    auto& cache = ctx->rt->program_cache();
    j["cache"] = {{"dir", rt.cache_dir()},
                  {"enabled", cache.enabled()},
                  {"disabled_reason", cache.enabled() ? "" : cache.disabled_reason()}};
    const auto& t = rt.tuning();
    j["gemm_tuning"] = {{"entry", t.name}, {"source", t.source}};
    for (const char* k : {"Xgemm", "XgemmDirect", "GemmRoutine"}) {
      try {
        j["gemm_tuning"]["in_force"][k] = skirt::current_clblast_params(d, k);
      } catch (const skirt::Error&) {
        j["gemm_tuning"]["in_force"][k] = "unavailable";
      }
    }
    j["kernel_programs"] = skirt::kernel_program_names();
    ctx->scratch = j.dump(2);
    copy_out(ctx->scratch, buf, capacity, needed);
  });
}

SKIRT_API skirt_status skirt_context_warmup(skirt_context* ctx) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    ctx->rt->build_all_programs();
  });
}

SKIRT_API void skirt_gemm_report_init(skirt_gemm_report* r) {
  if (!zero_init(r)) return;
}

SKIRT_API skirt_status skirt_context_gemm_selftest(skirt_context* ctx, uint64_t m, uint64_t n, uint64_t k, int repeats,
                                                   skirt_gemm_report* report) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need(report, "report");
    check_struct(report->struct_size, sizeof(skirt_gemm_report), "skirt_gemm_report");
    if (m == 0 && n == 0 && k == 0) m = 16384, n = 256, k = 256;
    if (m == 0 || n == 0 || k == 0)
      skirt::fail(skirt::ErrorCode::kInvalidSize, "gemm self-test: m, n, k must all be > 0 (or all 0 for the default)");
    if (repeats <= 0) skirt::fail(skirt::ErrorCode::kInvalidArgument, "gemm self-test: repeats must be > 0");
    check_gemm_shape(*ctx->rt, m, n, k, "gemm self-test");
    const auto g = skirt::measure_gemm(*ctx->rt, m, n, k, repeats);
    report->m = g.m, report->n = g.n, report->k = g.k;
    report->gflops = g.gflops;
    report->seconds = g.median_seconds;
    report->max_rel_error = g.max_rel_error;
    copy_str(report->path, g.path);
  });
}

SKIRT_API void skirt_tune_options_init(skirt_tune_options* o) {
  if (!zero_init(o)) return;
  o->fraction = 0.02;
  o->m = 4096, o->n = 256, o->k = 256;
}

SKIRT_API skirt_status skirt_context_tune(skirt_context* ctx, const skirt_tune_options* options) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    skirt::TuneOptions o;
    if (options) {
      check_struct(options->struct_size, sizeof(skirt_tune_options), "skirt_tune_options");
      o.fraction = options->fraction;
      if (options->m) o.m = options->m;
      if (options->n) o.n = options->n;
      if (options->k) o.k = options->k;
      if (options->progress) {
        auto fn = options->progress;
        void* user = options->user;
        o.progress = [fn, user](const std::string& s, double f, const std::string& m) {
          return fn(s.c_str(), f, m.c_str(), user) == 0;
        };
      }
    }
    check_gemm_shape(*ctx->rt, o.m, o.n, o.k, "tuning");
    skirt::tune_device(*ctx->rt, o);
  });
}

}  // extern "C"
