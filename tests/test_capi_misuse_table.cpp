// test_capi_misuse_table.cpp: every entry point of skirt.h under misuse, as one table (issue 16, item 7):
// NULL handles and outputs, too-small buffers, struct_size 0 / too small / too large, NaN/Inf in float
// inputs, zero and huge counts, and paths that are missing, directories, FIFOs, devices or unwritable.
// Each row expects a status (and, for failures, a message holding a fragment); a crash or a hang fails
// the suite. A last test parses skirt.h and fails for any function that has no row here. Linked like a
// host application (public library only); fast and leak-free so that it runs under ASan + UBSan.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "file_bytes.hpp"
#include "raw_enums.h"
#include "skirt.h"

#ifndef SKIRT_HEADER
#error "SKIRT_HEADER (the path of skirt.h) must be defined"
#endif

namespace fs = std::filesystem;

namespace {

const char* kTiny =
    R"({"batch": 2, "scan_points": 600, "coarse": {"query_res": 16, "epochs": 1, "code_dim": 8, "width": 16},
        "fine": {"query_res": 16, "epochs": 1, "width": 16, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
                 "geom_map_res": 16, "lbs_width": 16, "lbs_warmup_steps": 2},
        "field": {"res_xy": 16, "res_z": 8}})";

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

struct Row {
  const char* fn;    // the skirt.h function the row calls
  const char* what;  // the misuse
  skirt_status expect;
  std::function<skirt_status()> call;
  const char* message = "";  // for failures: a fragment of skirt_last_error()
};

// Objects the rows use: one context, body, dataset and tiny avatar, and paths of every kind.
struct World {
  skirt_context* ctx = nullptr;
  skirt_body* body = nullptr;
  skirt_dataset* ds = nullptr;
  skirt_avatar* avatar = nullptr;
  int32_t J = 0, V = 0, N = 0;
  fs::path dir;
  std::string missing, folder, fifo, file, garbage, empty, under_file, dev_zero = "/dev/zero";
};

World& world() {
  static World w;
  return w;
}

class CapiMisuseTable : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    World& w = world();
    w.dir = fs::temp_directory_path() / ("skirt_misuse_table_" + std::to_string(::getpid()));
    fs::create_directories(w.dir / "folder");
    w.missing = (w.dir / "missing.bin").string();
    w.folder = (w.dir / "folder").string();
    w.fifo = (w.dir / "fifo").string();
    ASSERT_EQ(::mkfifo(w.fifo.c_str(), 0644), 0);
    w.file = (w.dir / "file").string();
    skirt::test::spit(w.file, "a regular file");
    w.garbage = (w.dir / "garbage.bin").string();
    skirt::test::spit(w.garbage, std::string(300, '\x7f'));
    w.empty = (w.dir / "empty.bin").string();
    skirt::test::spit(w.empty, "");
    w.under_file = w.file + "/below";  // a path whose parent is a regular file: unwritable even as root
    ASSERT_EQ(skirt_context_create(nullptr, &w.ctx), SKIRT_OK) << skirt_last_error();
    skirt_procedural_options po;
    skirt_procedural_options_init(&po);
    ASSERT_EQ(skirt_body_create_procedural(&po, &w.body), SKIRT_OK) << skirt_last_error();
    ASSERT_EQ(skirt_body_info(w.body, &w.V, &w.J, nullptr), SKIRT_OK);
    skirt_synth_options so;
    skirt_synth_options_init(&so);
    so.outfit = "short_skirt";
    so.train_frames = 2, so.test_frames = 1, so.scan_points = 800, so.use_bvh = 0;
    ASSERT_EQ(skirt_dataset_synthesize(w.ctx, (w.dir / "data").string().c_str(), &so, &w.ds), SKIRT_OK)
        << skirt_context_last_error(w.ctx);
    skirt_train_options to;
    skirt_train_options_init(&to);
    to.overrides_json = kTiny;
    ASSERT_EQ(skirt_train(w.ctx, w.ds, &to, &w.avatar), SKIRT_OK) << skirt_context_last_error(w.ctx);
    ASSERT_EQ(skirt_avatar_num_points(w.avatar, &w.N), SKIRT_OK);
  }
  static void TearDownTestSuite() {
    World& w = world();
    skirt_avatar_destroy(w.avatar);
    skirt_dataset_destroy(w.ds);
    skirt_body_destroy(w.body);
    skirt_context_destroy(w.ctx);
    fs::remove_all(w.dir);
  }
};

// Poses of `frames` frames for J joints, one entry set to `bad` (when not 0).
std::vector<float> poses(int frames, int J, float bad = 0.f, size_t at = 4) {
  std::vector<float> p(size_t(frames) * J * 3, 0.05f);
  if (bad != 0.f) p[at] = bad;
  return p;
}

std::vector<float> cloud(size_t n, float bad = 0.f, size_t at = 7) {
  std::vector<float> p(3 * n);
  for (size_t i = 0; i < p.size(); ++i) p[i] = 0.3f * std::sin(0.71f * float(i) + 0.2f * float(i % 3));
  if (bad != 0.f) p[at] = bad;
  return p;
}

std::vector<float> normals(size_t n, float bad = 0.f) {
  std::vector<float> p(3 * n, 0.f);
  for (size_t i = 2; i < p.size(); i += 3) p[i] = 1.f;
  if (bad != 0.f) p[5] = bad;
  return p;
}

// struct_size variants: 0, one short of the first version, and larger than this header's (a newer caller).
template <class T, class Init>
T with_size(Init init, uint32_t size) {
  T t;
  init(&t);
  t.struct_size = size;
  return t;
}

std::vector<Row> rows() {
  World& w = world();
  const int J = w.J, V = w.V, N = w.N;
  constexpr uint32_t kHuge = 1u << 20;
  std::vector<Row> r;
  auto ok = [](std::function<void()> f) {
    return [f] {
      f();
      return SKIRT_OK;
    };
  };
  const auto A = SKIRT_ERROR_INVALID_ARGUMENT, S = SKIRT_ERROR_INVALID_SIZE, VAL = SKIRT_ERROR_INVALID_VALUE,
             IO = SKIRT_ERROR_IO, FMT = SKIRT_ERROR_FORMAT;

  // ---- version, status, errors, devices
  r.push_back({"skirt_version_major", "plain", SKIRT_OK, ok([] { EXPECT_EQ(skirt_version_major(), 0); })});
  r.push_back({"skirt_version_minor", "plain", SKIRT_OK, ok([] { EXPECT_GE(skirt_version_minor(), 0); })});
  r.push_back({"skirt_version_patch", "plain", SKIRT_OK, ok([] { EXPECT_GE(skirt_version_patch(), 0); })});
  r.push_back({"skirt_version_string", "plain", SKIRT_OK, ok([] { EXPECT_NE(skirt_version_string(), nullptr); })});
  r.push_back({"skirt_status_string", "out-of-range integers", SKIRT_OK, ok([] {
                 for (const int32_t v : {-1, 14, INT32_MAX, INT32_MIN})
                   EXPECT_STREQ(raw_status_string(v), "unknown status") << v;
               })});
  r.push_back({"skirt_last_error", "never NULL", SKIRT_OK, ok([] { EXPECT_NE(skirt_last_error(), nullptr); })});
  r.push_back({"skirt_device_info_init", "NULL", SKIRT_OK, ok([] { skirt_device_info_init(nullptr); })});
  r.push_back({"skirt_device_count", "NULL count", A, [] { return skirt_device_count(nullptr); }, "count is NULL"});
  r.push_back({"skirt_device_get", "NULL info", A, [] { return skirt_device_get(0, nullptr); }, "info is NULL"});
  r.push_back({"skirt_device_get", "huge index", A,
               [] {
                 skirt_device_info i;
                 skirt_device_info_init(&i);
                 return skirt_device_get(SIZE_MAX, &i);
               },
               "out of range"});
  for (const uint32_t size : {0u, uint32_t(sizeof(skirt_device_info) - 1)})
    r.push_back({"skirt_device_get", "struct_size too small", A,
                 [size] {
                   auto i = with_size<skirt_device_info>(skirt_device_info_init, size);
                   return skirt_device_get(0, &i);
                 },
                 "struct_size"});
  r.push_back({"skirt_device_get", "struct_size larger (newer caller)", SKIRT_OK, [] {
                 auto i = with_size<skirt_device_info>(skirt_device_info_init, kHuge);
                 return skirt_device_get(0, &i);
               }});

  // ---- contexts
  r.push_back({"skirt_context_options_init", "NULL", SKIRT_OK, ok([] { skirt_context_options_init(nullptr); })});
  r.push_back(
      {"skirt_context_create", "NULL out", A, [] { return skirt_context_create(nullptr, nullptr); }, "out is NULL"});
  for (const uint32_t size : {0u, uint32_t(sizeof(skirt_context_options) - 1)})
    r.push_back({"skirt_context_create", "struct_size too small", A,
                 [size] {
                   auto o = with_size<skirt_context_options>(skirt_context_options_init, size);
                   skirt_context* c = nullptr;
                   const skirt_status s = skirt_context_create(&o, &c);
                   EXPECT_EQ(c, nullptr);
                   return s;
                 },
                 "struct_size"});
  struct CtxCase {
    const char* what;
    std::function<void(skirt_context_options&)> edit;
    skirt_status expect;
    const char* message;
  };
  const std::vector<CtxCase> ctx_cases = {
      {"struct_size larger (newer caller)", [](skirt_context_options& o) { o.struct_size = kHuge; }, SKIRT_OK, ""},
      {"platform index out of range", [](skirt_context_options& o) { o.platform_index = 999; }, SKIRT_ERROR_NO_DEVICE,
       "platform"},
      {"negative platform index", [](skirt_context_options& o) { o.platform_index = -7; }, A, "platform"},
      {"device index out of range", [](skirt_context_options& o) { o.device_index = INT32_MAX; }, SKIRT_ERROR_NO_DEVICE,
       "device"},
      {"device name that matches nothing", [](skirt_context_options& o) { o.device_name = "no such device zz"; },
       SKIRT_ERROR_NO_DEVICE, "no OpenCL device matches"},
      {"cache_dir is a FIFO (cache off, no hang)", [&w](skirt_context_options& o) { o.cache_dir = w.fifo.c_str(); },
       SKIRT_OK, ""},
      {"cache_dir is a regular file", [&w](skirt_context_options& o) { o.cache_dir = w.file.c_str(); }, SKIRT_OK, ""},
      {"cache_dir under a regular file", [&w](skirt_context_options& o) { o.cache_dir = w.under_file.c_str(); },
       SKIRT_OK, ""},
  };
  for (const auto& c : ctx_cases)
    r.push_back({"skirt_context_create", c.what, c.expect,
                 [c] {
                   skirt_context_options o;
                   skirt_context_options_init(&o);
                   o.use_environment = 0;
                   c.edit(o);
                   skirt_context* ctx = nullptr;
                   const skirt_status s = skirt_context_create(&o, &ctx);
                   EXPECT_EQ(ctx != nullptr, s == SKIRT_OK);
                   skirt_context_destroy(ctx);
                   return s;
                 },
                 c.message});
  r.push_back({"skirt_context_create_from_cl", "NULL cl objects", A,
               [] {
                 skirt_context* c = nullptr;
                 return skirt_context_create_from_cl(nullptr, nullptr, nullptr, &c);
               },
               "is NULL"});
  r.push_back({"skirt_context_create_from_cl", "NULL out", A,
               [&w] {
                 void *cc = nullptr, *q = nullptr;
                 EXPECT_EQ(skirt_context_cl_handles(w.ctx, &cc, &q), SKIRT_OK);
                 return skirt_context_create_from_cl(cc, q, nullptr, nullptr);
               },
               "out is NULL"});
  r.push_back({"skirt_context_create_from_cl", "struct_size 0", A,
               [&w] {
                 void *cc = nullptr, *q = nullptr;
                 EXPECT_EQ(skirt_context_cl_handles(w.ctx, &cc, &q), SKIRT_OK);
                 auto o = with_size<skirt_context_options>(skirt_context_options_init, 0);
                 skirt_context* c = nullptr;
                 return skirt_context_create_from_cl(cc, q, &o, &c);
               },
               "struct_size"});
  r.push_back({"skirt_context_destroy", "NULL", SKIRT_OK, ok([] { skirt_context_destroy(nullptr); })});
  r.push_back(
      {"skirt_context_last_error", "NULL", SKIRT_OK, ok([] { EXPECT_STRNE(skirt_context_last_error(nullptr), ""); })});
  r.push_back({"skirt_context_device_info", "NULL context", A,
               [] {
                 skirt_device_info i;
                 skirt_device_info_init(&i);
                 return skirt_context_device_info(nullptr, &i);
               },
               "context"});
  r.push_back({"skirt_context_device_info", "NULL info", A, [&w] { return skirt_context_device_info(w.ctx, nullptr); },
               "info is NULL"});
  r.push_back({"skirt_context_device_info", "struct_size 0", A,
               [&w] {
                 auto i = with_size<skirt_device_info>(skirt_device_info_init, 0);
                 return skirt_context_device_info(w.ctx, &i);
               },
               "struct_size"});
  r.push_back({"skirt_context_cl_handles", "NULL context", A,
               [] {
                 void *a = nullptr, *b = nullptr;
                 return skirt_context_cl_handles(nullptr, &a, &b);
               },
               "context"});
  r.push_back({"skirt_context_cl_handles", "NULL outputs", A,
               [&w] { return skirt_context_cl_handles(w.ctx, nullptr, nullptr); }, "is NULL"});
  r.push_back({"skirt_context_info_json", "NULL context", A,
               [] { return skirt_context_info_json(nullptr, nullptr, 0, nullptr); }, "context"});
  r.push_back({"skirt_context_info_json", "NULL buffer with a capacity", A,
               [&w] { return skirt_context_info_json(w.ctx, nullptr, 64, nullptr); }, "buf is NULL"});
  r.push_back({"skirt_context_info_json", "size query", SKIRT_OK, [&w] {
                 size_t need = 0;
                 const skirt_status s = skirt_context_info_json(w.ctx, nullptr, 0, &need);
                 EXPECT_GT(need, 10u);
                 return s;
               }});
  r.push_back({"skirt_context_info_json", "too-small buffer (truncated, NUL-terminated)", S,
               [&w] {
                 char buf[8];
                 std::memset(buf, 'x', sizeof buf);
                 size_t need = 0;
                 const skirt_status s = skirt_context_info_json(w.ctx, buf, sizeof buf, &need);
                 EXPECT_EQ(buf[7], '\0');
                 EXPECT_GT(need, sizeof buf);
                 return s;
               },
               "too small"});
  r.push_back({"skirt_context_warmup", "NULL context", A, [] { return skirt_context_warmup(nullptr); }, "context"});

  // ---- GEMM self-test and tuning
  r.push_back({"skirt_gemm_report_init", "NULL", SKIRT_OK, ok([] { skirt_gemm_report_init(nullptr); })});
  struct GemmCase {
    const char* what;
    uint64_t m, n, k;
    int repeats;
    uint32_t size;
    skirt_status expect;
    const char* message;
  };
  const uint64_t big = uint64_t(1) << 32;
  const uint32_t rs = sizeof(skirt_gemm_report);
  for (const GemmCase& g : std::vector<GemmCase>{
           {"one dimension 0", 0, 64, 64, 1, rs, S, "m, n, k"},
           {"repeats 0", 64, 64, 64, 0, rs, A, "repeats"},
           {"negative repeats", 64, 64, 64, -3, rs, A, "repeats"},
           {"struct_size 0", 64, 64, 64, 1, 0, A, "struct_size"},
           {"struct_size too small", 64, 64, 64, 1, rs - 1, A, "struct_size"},
           {"shape whose products overflow 64 bits", big, big, big, 1, rs, S, "too large"},
           {"shape beyond the device's allocation limit", uint64_t(1) << 24, 64, uint64_t(1) << 24, 1, rs, S,
            "too large"},
           {"small shape, struct_size larger (newer caller)", 32, 16, 16, 1, kHuge, SKIRT_OK, ""},
       })
    r.push_back({"skirt_context_gemm_selftest", g.what, g.expect,
                 [&w, g] {
                   auto rep = with_size<skirt_gemm_report>(skirt_gemm_report_init, g.size);
                   return skirt_context_gemm_selftest(w.ctx, g.m, g.n, g.k, g.repeats, &rep);
                 },
                 g.message});
  r.push_back({"skirt_context_gemm_selftest", "NULL context", A,
               [] {
                 skirt_gemm_report rep;
                 skirt_gemm_report_init(&rep);
                 return skirt_context_gemm_selftest(nullptr, 0, 0, 0, 1, &rep);
               },
               "context"});
  r.push_back({"skirt_context_gemm_selftest", "NULL report", A,
               [&w] { return skirt_context_gemm_selftest(w.ctx, 0, 0, 0, 1, nullptr); }, "report is NULL"});
  r.push_back({"skirt_tune_options_init", "NULL", SKIRT_OK, ok([] { skirt_tune_options_init(nullptr); })});
  r.push_back(
      {"skirt_context_tune", "NULL context", A, [] { return skirt_context_tune(nullptr, nullptr); }, "context"});
  r.push_back({"skirt_context_tune", "struct_size 0", A,
               [&w] {
                 auto o = with_size<skirt_tune_options>(skirt_tune_options_init, 0);
                 return skirt_context_tune(w.ctx, &o);
               },
               "struct_size"});
  for (const double f : {double(kNaN), double(kInf), -0.5, 0.0, 1.5})
    r.push_back({"skirt_context_tune", "fraction NaN/Inf/out of (0, 1]", A,
                 [&w, f] {
                   skirt_tune_options o;
                   skirt_tune_options_init(&o);
                   o.fraction = f;
                   return skirt_context_tune(w.ctx, &o);
                 },
                 "fraction"});
  r.push_back({"skirt_context_tune", "huge tuning shape", S,
               [&w] {
                 skirt_tune_options o;
                 skirt_tune_options_init(&o);
                 o.m = o.n = o.k = uint64_t(1) << 40;
                 return skirt_context_tune(w.ctx, &o);
               },
               "too large"});

  // ---- bodies
  r.push_back({"skirt_procedural_options_init", "NULL", SKIRT_OK, ok([] { skirt_procedural_options_init(nullptr); })});
  r.push_back({"skirt_body_create_procedural", "NULL out", A,
               [] { return skirt_body_create_procedural(nullptr, nullptr); }, "out is NULL"});
  struct BodyCase {
    const char* what;
    std::function<void(skirt_procedural_options&)> edit;
    skirt_status expect;
    const char* message;
  };
  for (const BodyCase& c : std::vector<BodyCase>{
           {"struct_size 0", [](skirt_procedural_options& o) { o.struct_size = 0; }, A, "struct_size"},
           {"struct_size too small",
            [](skirt_procedural_options& o) { o.struct_size = sizeof(skirt_procedural_options) - 1; }, A,
            "struct_size"},
           {"NaN height", [](skirt_procedural_options& o) { o.height = kNaN; }, A, "height"},
           {"Inf girth", [](skirt_procedural_options& o) { o.girth = kInf; }, A, "girth"},
           {"-Inf hips", [](skirt_procedural_options& o) { o.hips = -kInf; }, A, "hips"},
           {"0 vertices", [](skirt_procedural_options& o) { o.target_vertices = 0; }, A, "target_vertices"},
           {"negative vertices", [](skirt_procedural_options& o) { o.target_vertices = -5; }, A, "target_vertices"},
           {"INT32_MAX vertices", [](skirt_procedural_options& o) { o.target_vertices = INT32_MAX; }, A,
            "target_vertices"},
       })
    r.push_back({"skirt_body_create_procedural", c.what, c.expect,
                 [c] {
                   skirt_procedural_options o;
                   skirt_procedural_options_init(&o);
                   c.edit(o);
                   skirt_body* b = nullptr;
                   const skirt_status s = skirt_body_create_procedural(&o, &b);
                   EXPECT_EQ(b, nullptr);
                   skirt_body_destroy(b);
                   return s;
                 },
                 c.message});
  // Every path-taking function: missing, a directory, a FIFO (must not block), /dev/zero (must not grow
  // without end), an empty file and garbage.
  struct PathCase {
    const char* what;
    std::string path;
    skirt_status expect;
  };
  const std::vector<PathCase> bad_inputs = {
      {"missing file", w.missing, IO}, {"directory", w.folder, IO},  {"FIFO", w.fifo, IO},
      {"/dev/zero", w.dev_zero, IO},   {"empty file", w.empty, FMT}, {"garbage file", w.garbage, FMT},
  };
  auto path_rows = [&r](const char* fn, const std::vector<PathCase>& cases,
                        const std::function<skirt_status(const char*)>& call) {
    for (const auto& c : cases) {
      const std::string p = c.path;
      r.push_back({fn, c.what, c.expect, [call, p] { return call(p.c_str()); }, ""});
    }
    r.push_back({fn, "NULL path", SKIRT_ERROR_INVALID_ARGUMENT, [call] { return call(nullptr); }, "NULL"});
  };
  path_rows("skirt_body_load_npz", bad_inputs, [](const char* p) {
    skirt_body* b = nullptr;
    const skirt_status s = skirt_body_load_npz(p, &b);
    EXPECT_EQ(b, nullptr);
    skirt_body_destroy(b);
    return s;
  });
  r.push_back({"skirt_body_load_npz", "NULL out", A, [&w] { return skirt_body_load_npz(w.garbage.c_str(), nullptr); },
               "out is NULL"});
  r.push_back({"skirt_body_destroy", "NULL", SKIRT_OK, ok([] { skirt_body_destroy(nullptr); })});
  r.push_back(
      {"skirt_body_info", "NULL body", A, [] { return skirt_body_info(nullptr, nullptr, nullptr, nullptr); }, "body"});
  r.push_back({"skirt_body_info", "NULL outputs are allowed", SKIRT_OK,
               [&w] { return skirt_body_info(w.body, nullptr, nullptr, nullptr); }});
  struct PoseCase {
    const char* what;
    bool ctx, body, poses, out;
    int32_t frames;
    size_t capacity;  // in frames of output
    float bad_pose, bad_trans;
    skirt_status expect;
    const char* message;
  };
  const std::vector<PoseCase> pose_cases = {
      {"NULL context", false, true, true, true, 1, 1, 0, 0, A, "context"},
      {"NULL body", true, false, true, true, 1, 1, 0, 0, A, "body"},
      {"NULL poses", true, true, false, true, 1, 1, 0, 0, A, "pose"},
      {"NULL output", true, true, true, false, 1, 1, 0, 0, A, "NULL"},
      {"0 frames", true, true, true, true, 0, 1, 0, 0, S, "frames"},
      {"negative frames", true, true, true, true, -4, 1, 0, 0, S, "frames"},
      {"INT32_MAX frames, small buffer", true, true, true, true, INT32_MAX, 1, 0, 0, S, "buffer"},
      {"too-small buffer", true, true, true, true, 2, 1, 0, 0, S, "buffer"},
      {"NaN pose", true, true, true, true, 1, 1, kNaN, 0, VAL, "NaN"},
      {"Inf pose", true, true, true, true, 1, 1, kInf, 0, VAL, "NaN"},
      {"NaN translation", true, true, true, true, 1, 1, 0, kNaN, VAL, "NaN"},
  };
  for (const auto& c : pose_cases) {
    r.push_back({"skirt_body_pose", c.what, c.expect,
                 [&w, c, J, V] {
                   const int32_t f = std::max(1, std::min(c.frames, 2));
                   auto p = poses(f, J, c.bad_pose);
                   std::vector<float> t(3 * size_t(f), 0.f), out(size_t(c.capacity) * V * 3);
                   if (c.bad_trans != 0) t[1] = c.bad_trans;
                   return skirt_body_pose(c.ctx ? w.ctx : nullptr, c.body ? w.body : nullptr,
                                          c.poses ? p.data() : nullptr, t.data(), c.frames,
                                          c.out ? out.data() : nullptr, out.size());
                 },
                 c.message});
    if (c.frames > 1 || c.frames < 0) continue;  // posmap poses one frame
    r.push_back({"skirt_body_posmap", c.what, c.frames == 0 ? A : c.expect,
                 [&w, c, J] {
                   auto p = poses(1, J, c.bad_pose);
                   std::vector<float> t(3, 0.f), out(size_t(16) * 16 * 3);
                   if (c.bad_trans != 0) t[1] = c.bad_trans;
                   return skirt_body_posmap(c.ctx ? w.ctx : nullptr, c.body ? w.body : nullptr,
                                            c.poses ? p.data() : nullptr, t.data(), c.frames == 0 ? 7 : 16,
                                            c.out ? out.data() : nullptr, out.size());
                 },
                 c.frames == 0 ? "resolution" : c.message});
  }
  r.push_back({"skirt_body_posmap", "huge resolution", A,
               [&w, J] {
                 auto p = poses(1, J);
                 std::vector<float> out(16);
                 return skirt_body_posmap(w.ctx, w.body, p.data(), nullptr, INT32_MAX, out.data(), out.size());
               },
               "resolution"});
  r.push_back({"skirt_body_posmap", "too-small buffer", S,
               [&w, J] {
                 auto p = poses(1, J);
                 std::vector<float> out(16);
                 return skirt_body_posmap(w.ctx, w.body, p.data(), nullptr, 16, out.data(), out.size());
               },
               "buffer"});

  // ---- datasets
  r.push_back({"skirt_synth_options_init", "NULL", SKIRT_OK, ok([] { skirt_synth_options_init(nullptr); })});
  struct SynthCase {
    const char* what;
    std::function<void(skirt_synth_options&)> edit;
    std::string folder;
    skirt_status expect;
    const char* message;
  };
  const std::string new_folder = (w.dir / "never_written").string();
  for (const SynthCase& c : std::vector<SynthCase>{
           {"struct_size 0", [](skirt_synth_options& o) { o.struct_size = 0; }, new_folder, A, "struct_size"},
           {"struct_size too small", [](skirt_synth_options& o) { o.struct_size = sizeof(skirt_synth_options) - 1; },
            new_folder, A, "struct_size"},
           {"0 train frames", [](skirt_synth_options& o) { o.train_frames = 0; }, new_folder, A, "frames"},
           {"negative test frames", [](skirt_synth_options& o) { o.test_frames = -1; }, new_folder, A, "frames"},
           {"0 scan points", [](skirt_synth_options& o) { o.scan_points = 0; }, new_folder, A, "points"},
           {"negative scan points", [](skirt_synth_options& o) { o.scan_points = INT32_MIN; }, new_folder, A, "points"},
           {"unknown outfit", [](skirt_synth_options& o) { o.outfit = "ball_gown"; }, new_folder, A, "ball_gown"},
           {"folder is a regular file",
            [](skirt_synth_options& o) { o.train_frames = 1, o.test_frames = 1, o.scan_points = 200, o.use_bvh = 0; },
            w.file, IO, ""},
           {"folder under a regular file",
            [](skirt_synth_options& o) { o.train_frames = 1, o.test_frames = 1, o.scan_points = 200, o.use_bvh = 0; },
            w.under_file, IO, ""},
       })
    r.push_back({"skirt_dataset_synthesize", c.what, c.expect,
                 [&w, c] {
                   skirt_synth_options o;
                   skirt_synth_options_init(&o);
                   c.edit(o);
                   skirt_dataset* d = nullptr;
                   const skirt_status s = skirt_dataset_synthesize(w.ctx, c.folder.c_str(), &o, &d);
                   EXPECT_EQ(d, nullptr);
                   skirt_dataset_destroy(d);
                   return s;
                 },
                 c.message});
  r.push_back({"skirt_dataset_synthesize", "NULL context", A,
               [new_folder] {
                 skirt_dataset* d = nullptr;
                 return skirt_dataset_synthesize(nullptr, new_folder.c_str(), nullptr, &d);
               },
               "context"});
  r.push_back({"skirt_dataset_synthesize", "NULL folder", A,
               [&w] {
                 skirt_dataset* d = nullptr;
                 return skirt_dataset_synthesize(w.ctx, nullptr, nullptr, &d);
               },
               "folder is NULL"});
  r.push_back({"skirt_dataset_synthesize", "NULL out", A,
               [&w, new_folder] { return skirt_dataset_synthesize(w.ctx, new_folder.c_str(), nullptr, nullptr); },
               "out is NULL"});
  path_rows("skirt_dataset_open",
            {{"missing folder", w.missing, IO},
             {"a regular file", w.file, IO},
             {"a FIFO", w.fifo, IO},
             {"an empty folder", w.folder, FMT}},
            [](const char* p) {
              skirt_dataset* d = nullptr;
              const skirt_status s = skirt_dataset_open(p, &d);
              EXPECT_EQ(d, nullptr);
              skirt_dataset_destroy(d);
              return s;
            });
  r.push_back({"skirt_dataset_open", "NULL out", A, [&w] { return skirt_dataset_open(w.folder.c_str(), nullptr); },
               "out is NULL"});
  r.push_back({"skirt_dataset_destroy", "NULL", SKIRT_OK, ok([] { skirt_dataset_destroy(nullptr); })});
  const int32_t bad_split = 5;
  r.push_back({"skirt_dataset_frame_count", "NULL dataset", A,
               [] {
                 int32_t f = 0;
                 return skirt_dataset_frame_count(nullptr, SKIRT_SPLIT_TRAIN, &f);
               },
               "dataset"});
  r.push_back({"skirt_dataset_frame_count", "NULL frames", A,
               [&w] { return skirt_dataset_frame_count(w.ds, SKIRT_SPLIT_TRAIN, nullptr); }, "frames is NULL"});
  r.push_back({"skirt_dataset_frame_count", "split out of range", A,
               [&w, bad_split] {
                 int32_t f = 0;
                 return raw_dataset_frame_count(w.ds, bad_split, &f);
               },
               "unknown split"});
  r.push_back({"skirt_dataset_scan", "NULL count", A,
               [&w] { return skirt_dataset_scan(w.ds, SKIRT_SPLIT_TRAIN, 0, nullptr, nullptr, 0, nullptr); },
               "count is NULL"});
  r.push_back({"skirt_dataset_scan", "NULL dataset", A,
               [] {
                 size_t c = 0;
                 return skirt_dataset_scan(nullptr, SKIRT_SPLIT_TRAIN, 0, nullptr, nullptr, 0, &c);
               },
               "dataset"});
  for (const int32_t frame : {-1, 2, INT32_MAX})
    r.push_back({"skirt_dataset_scan", "frame out of range", A,
                 [&w, frame] {
                   size_t c = 0;
                   return skirt_dataset_scan(w.ds, SKIRT_SPLIT_TRAIN, frame, nullptr, nullptr, 0, &c);
                 },
                 "out of range"});
  r.push_back({"skirt_dataset_scan", "too-small buffer", S,
               [&w] {
                 size_t c = 0;
                 std::vector<float> p(30);
                 return skirt_dataset_scan(w.ds, SKIRT_SPLIT_TRAIN, 0, p.data(), nullptr, p.size(), &c);
               },
               "buffers hold"});
  r.push_back({"skirt_dataset_scan", "split out of range", A,
               [&w, bad_split] {
                 size_t c = 0;
                 return raw_dataset_scan(w.ds, bad_split, 0, nullptr, nullptr, 0, &c);
               },
               "unknown split"});
  r.push_back({"skirt_dataset_joint_count", "NULL dataset", A,
               [] {
                 int32_t j = 0;
                 return skirt_dataset_joint_count(nullptr, &j);
               },
               "dataset"});
  r.push_back({"skirt_dataset_joint_count", "NULL joints", A, [&w] { return skirt_dataset_joint_count(w.ds, nullptr); },
               "joints is NULL"});
  r.push_back({"skirt_dataset_pose", "NULL pose", A,
               [&w] {
                 float t[3];
                 return skirt_dataset_pose(w.ds, SKIRT_SPLIT_TRAIN, 0, nullptr, 0, t);
               },
               "pose is NULL"});
  r.push_back({"skirt_dataset_pose", "NULL trans", A,
               [&w, J] {
                 std::vector<float> p(size_t(J) * 3);
                 return skirt_dataset_pose(w.ds, SKIRT_SPLIT_TRAIN, 0, p.data(), p.size(), nullptr);
               },
               "trans is NULL"});
  r.push_back({"skirt_dataset_pose", "too-small buffer", S,
               [&w] {
                 std::vector<float> p(5);
                 float t[3];
                 return skirt_dataset_pose(w.ds, SKIRT_SPLIT_TRAIN, 0, p.data(), p.size(), t);
               },
               "pose holds"});
  r.push_back({"skirt_dataset_pose", "frame out of range", A,
               [&w, J] {
                 std::vector<float> p(size_t(J) * 3);
                 float t[3];
                 return skirt_dataset_pose(w.ds, SKIRT_SPLIT_TEST, 1, p.data(), p.size(), t);
               },
               "out of range"});

  // ---- training and avatars
  r.push_back({"skirt_train_options_init", "NULL", SKIRT_OK, ok([] { skirt_train_options_init(nullptr); })});
  struct TrainCase {
    const char* what;
    std::function<void(skirt_train_options&)> edit;
    skirt_status expect;
    const char* message;
  };
  const std::vector<TrainCase> train_cases = {
      {"struct_size 0", [](skirt_train_options& o) { o.struct_size = 0; }, A, "struct_size"},
      {"struct_size too small", [](skirt_train_options& o) { o.struct_size = sizeof(skirt_train_options) - 1; }, A,
       "struct_size"},
      {"unknown preset", [](skirt_train_options& o) { o.preset = "medium"; }, A, "medium"},
      {"unknown method", [](skirt_train_options& o) { o.method = "nerf"; }, A, "nerf"},
      {"overrides not JSON", [](skirt_train_options& o) { o.overrides_json = "{ nope"; }, A, "overrides_json"},
      {"overrides an array", [](skirt_train_options& o) { o.overrides_json = "[1]"; }, A, "not a JSON object"},
      {"overrides 1e999", [](skirt_train_options& o) { o.overrides_json = R"({"optim": {"lr_network": 1e999}})"; }, A,
       "1e999"},
      {"overrides a negative rate",
       [](skirt_train_options& o) { o.overrides_json = R"({"optim": {"lr_network": -1}})"; }, A, "lr_network"},
      {"overrides huge epochs", [](skirt_train_options& o) { o.overrides_json = R"({"fine": {"epochs": 1e300}})"; }, A,
       "epochs"},
  };
  for (const auto& c : train_cases) {
    r.push_back({"skirt_config_json", c.what, c.expect,
                 [c] {
                   skirt_train_options o;
                   skirt_train_options_init(&o);
                   c.edit(o);
                   size_t need = 0;
                   return skirt_config_json(&o, nullptr, 0, &need);
                 },
                 c.message});
    r.push_back({"skirt_train", c.what, c.expect,
                 [&w, c] {
                   skirt_train_options o;
                   skirt_train_options_init(&o);
                   o.overrides_json = kTiny;
                   c.edit(o);
                   skirt_avatar* a = nullptr;
                   const skirt_status s = skirt_train(w.ctx, w.ds, &o, &a);
                   EXPECT_EQ(a, nullptr);
                   skirt_avatar_destroy(a);
                   return s;
                 },
                 c.message});
  }
  r.push_back({"skirt_config_json", "too-small buffer", S,
               [] {
                 char buf[4];
                 return skirt_config_json(nullptr, buf, sizeof buf, nullptr);
               },
               "too small"});
  r.push_back({"skirt_config_json", "NULL buffer with a capacity", A,
               [] { return skirt_config_json(nullptr, nullptr, 10, nullptr); }, "buf is NULL"});
  for (const auto& [what, dir] :
       std::vector<std::pair<const char*, std::string>>{{"checkpoint folder is a regular file", w.file},
                                                        {"checkpoint folder is a FIFO", w.fifo},
                                                        {"checkpoint folder under a regular file", w.under_file}})
    r.push_back({"skirt_train", what, IO,
                 [&w, d = dir] {
                   skirt_train_options o;
                   skirt_train_options_init(&o);
                   o.overrides_json = kTiny;
                   o.checkpoint_dir = d.c_str();
                   skirt_avatar* a = nullptr;
                   return skirt_train(w.ctx, w.ds, &o, &a);
                 },
                 "checkpoint folder"});
  r.push_back({"skirt_train", "NULL context", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 return skirt_train(nullptr, w.ds, nullptr, &a);
               },
               "context"});
  r.push_back({"skirt_train", "NULL dataset", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 return skirt_train(w.ctx, nullptr, nullptr, &a);
               },
               "dataset is NULL"});
  r.push_back(
      {"skirt_train", "NULL out", A, [&w] { return skirt_train(w.ctx, w.ds, nullptr, nullptr); }, "out is NULL"});
  // ---- several outfits (skirt_train_outfits, the outfit list, fitting a new outfit to one scan)
  r.push_back({"skirt_train_outfits", "NULL context", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 const skirt_dataset* d[] = {w.ds};
                 return skirt_train_outfits(nullptr, d, nullptr, 1, nullptr, &a);
               },
               "context"});
  r.push_back({"skirt_train_outfits", "NULL datasets", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 return skirt_train_outfits(w.ctx, nullptr, nullptr, 1, nullptr, &a);
               },
               "datasets is NULL"});
  r.push_back({"skirt_train_outfits", "a NULL dataset in the list", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 const skirt_dataset* d[] = {w.ds, nullptr};
                 return skirt_train_outfits(w.ctx, d, nullptr, 2, nullptr, &a);
               },
               "datasets[1]: dataset is NULL"});
  for (const int32_t count : {0, -1, 1001})
    r.push_back({"skirt_train_outfits", "count out of range", A,
                 [&w, count] {
                   skirt_avatar* a = nullptr;
                   const skirt_dataset* d[] = {w.ds};
                   return skirt_train_outfits(w.ctx, d, nullptr, count, nullptr, &a);
                 },
                 "count must be"});
  r.push_back({"skirt_train_outfits", "two outfits of one name", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 const skirt_dataset* d[] = {w.ds, w.ds};
                 const char* n[] = {"same", "same"};
                 skirt_train_options o;
                 skirt_train_options_init(&o);
                 o.overrides_json = kTiny;
                 return skirt_train_outfits(w.ctx, d, n, 2, &o, &a);
               },
               "outfit names must differ"});
  r.push_back({"skirt_train_outfits", "an invalid outfit name", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 const skirt_dataset* d[] = {w.ds};
                 const char* n[] = {"no spaces allowed"};
                 skirt_train_options o;
                 skirt_train_options_init(&o);
                 o.overrides_json = kTiny;
                 return skirt_train_outfits(w.ctx, d, n, 1, &o, &a);
               },
               "not a valid outfit name"});
  r.push_back({"skirt_train_outfits", "a NULL name", A,
               [&w] {
                 skirt_avatar* a = nullptr;
                 const skirt_dataset* d[] = {w.ds};
                 const char* n[] = {nullptr};
                 return skirt_train_outfits(w.ctx, d, n, 1, nullptr, &a);
               },
               "names[k] is NULL"});
  r.push_back({"skirt_train_outfits", "NULL out", A,
               [&w] {
                 const skirt_dataset* d[] = {w.ds};
                 return skirt_train_outfits(w.ctx, d, nullptr, 1, nullptr, nullptr);
               },
               "out is NULL"});
  r.push_back({"skirt_avatar_outfit_count", "NULL avatar", A,
               [] {
                 int32_t n = 0;
                 return skirt_avatar_outfit_count(nullptr, &n);
               },
               "avatar"});
  r.push_back({"skirt_avatar_outfit_count", "NULL count", A,
               [&w] { return skirt_avatar_outfit_count(w.avatar, nullptr); }, "count is NULL"});
  r.push_back({"skirt_avatar_outfit_name", "NULL avatar", A,
               [] {
                 size_t n = 0;
                 return skirt_avatar_outfit_name(nullptr, 0, nullptr, 0, &n, nullptr);
               },
               "avatar"});
  for (const int32_t index : {-1, 1000})
    r.push_back({"skirt_avatar_outfit_name", "index out of range", A,
                 [&w, index] {
                   char buf[64];
                   return skirt_avatar_outfit_name(w.avatar, index, buf, sizeof buf, nullptr, nullptr);
                 },
                 "out of range"});
  r.push_back({"skirt_avatar_outfit_name", "too-small buffer", S,
               [&w] {
                 char buf[2];
                 size_t need = 0;
                 const skirt_status s = skirt_avatar_outfit_name(w.avatar, 0, buf, sizeof buf, &need, nullptr);
                 EXPECT_EQ(need, std::strlen("short_skirt") + 1);
                 return s;
               },
               "buffer too small"});
  r.push_back({"skirt_avatar_outfit_name", "NULL buffer with a capacity", A,
               [&w] { return skirt_avatar_outfit_name(w.avatar, 0, nullptr, 8, nullptr, nullptr); }, "buf"});
  r.push_back({"skirt_avatar_select_outfit", "NULL avatar", A, [] { return skirt_avatar_select_outfit(nullptr, "x"); },
               "avatar"});
  r.push_back({"skirt_avatar_select_outfit", "NULL name", A,
               [&w] { return skirt_avatar_select_outfit(w.avatar, nullptr); }, "name is NULL"});
  r.push_back({"skirt_avatar_select_outfit", "unknown outfit", A,
               [&w] { return skirt_avatar_select_outfit(w.avatar, "jacket"); }, "its outfits: short_skirt"});
  r.push_back({"skirt_avatar_select_outfit", "its own outfit", SKIRT_OK,
               [&w] { return skirt_avatar_select_outfit(w.avatar, "short_skirt"); }});
  {
    auto eval_naked = [&w](bool ctx, bool ds, bool out, int32_t split, uint32_t size) {
      return [&w, ctx, ds, out, split, size] {
        skirt_metrics m;
        skirt_metrics_init(&m);
        if (size != 1) m.struct_size = size;
        const skirt_status s =
            raw_body_evaluate(ctx ? w.ctx : nullptr, nullptr, ds ? w.ds : nullptr, split, out ? &m : nullptr);
        if (s == SKIRT_OK) EXPECT_GT(m.cd, 0.0);
        return s;
      };
    };
    r.push_back({"skirt_body_evaluate", "NULL context", A, eval_naked(false, true, true, 1, 1), "context"});
    r.push_back({"skirt_body_evaluate", "NULL dataset", A, eval_naked(true, false, true, 1, 1), "dataset is NULL"});
    r.push_back({"skirt_body_evaluate", "NULL out", A, eval_naked(true, true, false, 1, 1), "out is NULL"});
    r.push_back({"skirt_body_evaluate", "split 7", A, eval_naked(true, true, true, 7, 1), "unknown split"});
    r.push_back({"skirt_body_evaluate", "struct_size 0", A, eval_naked(true, true, true, 1, 0), "struct_size"});
    r.push_back({"skirt_body_evaluate", "the test split", SKIRT_OK, eval_naked(true, true, true, 1, 1)});
  }
  r.push_back({"skirt_fit_options_init", "NULL", SKIRT_OK, ok([] { skirt_fit_options_init(nullptr); })});
  {
    struct FitCase {
      const char* what;
      bool ctx, avatar, points, normals, pose, options;
      size_t count, pose_count;
      float bad_point, bad_pose;
      const char* name;
      uint32_t struct_size;  // 0: the init's
      int32_t fine_steps;
      float lr;
      skirt_status expect;
      const char* message;
    };
    const size_t P = 100, Pc = size_t(J) * 3;
    const std::vector<FitCase> cases = {
        {"NULL context", false, true, true, true, true, true, P, Pc, 0, 0, "n", 0, 1, 5e-3f, A, "context"},
        {"NULL avatar", true, false, true, true, true, true, P, Pc, 0, 0, "n", 0, 1, 5e-3f, A, "avatar"},
        {"NULL scan_points", true, true, false, true, true, true, P, Pc, 0, 0, "n", 0, 1, 5e-3f, A, "scan_points"},
        {"NULL scan_normals", true, true, true, false, true, true, P, Pc, 0, 0, "n", 0, 1, 5e-3f, A, "scan_normals"},
        {"NULL pose", true, true, true, true, false, true, P, Pc, 0, 0, "n", 0, 1, 5e-3f, A, "pose is NULL"},
        {"NULL options", true, true, true, true, true, false, P, Pc, 0, 0, "n", 0, 1, 5e-3f, A, "options is NULL"},
        {"0 points", true, true, true, true, true, true, 0, Pc, 0, 0, "n", 0, 1, 5e-3f, S, "no points"},
        {"10 points", true, true, true, true, true, true, 10, Pc, 0, 0, "n", 0, 1, 5e-3f, S, "at least 16"},
        {"huge count", true, true, true, true, true, true, size_t(1) << 40, Pc, 0, 0, "n", 0, 1, 5e-3f, S, "too many"},
        {"pose of 6 values", true, true, true, true, true, true, P, 6, 0, 0, "n", 0, 1, 5e-3f, S, "the body needs"},
        {"0 pose values", true, true, true, true, true, true, P, 0, 0, 0, "n", 0, 1, 5e-3f, S, "pose_count"},
        {"NaN point", true, true, true, true, true, true, P, Pc, kNaN, 0, "n", 0, 1, 5e-3f, VAL, "NaN"},
        {"NaN pose", true, true, true, true, true, true, P, Pc, 0, kNaN, "n", 0, 1, 5e-3f, VAL, "NaN"},
        {"Inf pose", true, true, true, true, true, true, P, Pc, 0, kInf, "n", 0, 1, 5e-3f, VAL, "NaN"},
        {"NULL name", true, true, true, true, true, true, P, Pc, 0, 0, nullptr, 0, 1, 5e-3f, A, "name is NULL"},
        {"invalid name", true, true, true, true, true, true, P, Pc, 0, 0, "a/b", 0, 1, 5e-3f, A, "valid outfit name"},
        {"name taken", true, true, true, true, true, true, P, Pc, 0, 0, "short_skirt", 0, 1, 5e-3f, A,
         "already has an outfit named 'short_skirt'"},
        {"struct_size 0", true, true, true, true, true, true, P, Pc, 0, 0, "n", 1, 1, 5e-3f, A, "struct_size"},
        {"negative steps", true, true, true, true, true, true, P, Pc, 0, 0, "n", 0, -1, 5e-3f, A, "steps"},
        {"huge steps", true, true, true, true, true, true, P, Pc, 0, 0, "n", 0, 1 << 30, 5e-3f, A, "steps"},
        {"NaN lr", true, true, true, true, true, true, P, Pc, 0, 0, "n", 0, 1, kNaN, A, "learning rate"},
        {"0 lr", true, true, true, true, true, true, P, Pc, 0, 0, "n", 0, 1, 0.f, A, "learning rate"},
    };
    for (const auto& c : cases)
      r.push_back({"skirt_avatar_fit", c.what, c.expect,
                   [&w, c, J] {
                     skirt_fit_options o;
                     skirt_fit_options_init(&o);
                     o.name = c.name;
                     if (c.struct_size) o.struct_size = 0;
                     o.coarse_steps = 1, o.fine_steps = c.fine_steps, o.lr = c.lr;
                     const size_t n = std::min<size_t>(c.count, 1000);
                     auto p = cloud(std::max<size_t>(n, 1), c.bad_point);
                     auto nr = normals(std::max<size_t>(n, 1));
                     auto po = poses(1, J, c.bad_pose);
                     po.resize(std::max<size_t>(po.size(), c.pose_count));
                     return skirt_avatar_fit(c.ctx ? w.ctx : nullptr, c.avatar ? w.avatar : nullptr, nullptr,
                                             c.points ? p.data() : nullptr, c.normals ? nr.data() : nullptr, c.count,
                                             c.pose ? po.data() : nullptr, c.pose_count, nullptr,
                                             c.options ? &o : nullptr);
                   },
                   c.message});
    // The files: missing, a directory, a FIFO, a device, garbage.
    const std::string frame = (w.dir / "data" / "frames" / "train" / "frame_0000").string();
    struct FileCase {
      const char* what;
      std::string ply, npz;
      skirt_status expect;
      const char* message;
    };
    const std::vector<FileCase> files = {
        {"missing scan", w.missing, frame + ".npz", IO, "no such file (the scan to fit)"},
        {"missing pose", frame + ".ply", w.missing, IO, "no such file (the pose to fit)"},
        {"scan is a directory", w.folder, frame + ".npz", IO, "no such file"},
        {"scan is a FIFO", w.fifo, frame + ".npz", IO, "no such file"},
        {"scan is a device", w.dev_zero, frame + ".npz", IO, "no such file"},
        {"scan is garbage", w.garbage, frame + ".npz", FMT, ""},
        {"pose is garbage", frame + ".ply", w.garbage, FMT, ""},
    };
    for (const auto& c : files)
      r.push_back({"skirt_avatar_fit_files", c.what, c.expect,
                   [&w, c] {
                     skirt_fit_options o;
                     skirt_fit_options_init(&o);
                     o.name = "from_files";
                     return skirt_avatar_fit_files(w.ctx, w.avatar, c.ply.c_str(), c.npz.c_str(), &o);
                   },
                   c.message});
    r.push_back({"skirt_avatar_fit_files", "NULL context", A,
                 [&w] { return skirt_avatar_fit_files(nullptr, w.avatar, "a", "b", nullptr); }, "context"});
    r.push_back({"skirt_avatar_fit_files", "NULL avatar", A,
                 [&w] { return skirt_avatar_fit_files(w.ctx, nullptr, "a", "b", nullptr); }, "avatar"});
    r.push_back({"skirt_avatar_fit_files", "NULL scan_ply", A,
                 [&w] { return skirt_avatar_fit_files(w.ctx, w.avatar, nullptr, "b", nullptr); }, "scan_ply"});
    r.push_back({"skirt_avatar_fit_files", "NULL options", A,
                 [&w, frame] {
                   return skirt_avatar_fit_files(w.ctx, w.avatar, (frame + ".ply").c_str(), (frame + ".npz").c_str(),
                                                 nullptr);
                 },
                 "options is NULL"});
    // A valid fit of one step each: the outfit is added (and a second one of that name is refused).
    r.push_back({"skirt_avatar_fit_files", "one step each", SKIRT_OK, [&w, frame] {
                   skirt_fit_options o;
                   skirt_fit_options_init(&o);
                   o.name = "fitted_here";
                   o.coarse_steps = 1, o.fine_steps = 1;
                   const skirt_status s =
                       skirt_avatar_fit_files(w.ctx, w.avatar, (frame + ".ply").c_str(), (frame + ".npz").c_str(), &o);
                   int32_t n = 0;
                   EXPECT_EQ(skirt_avatar_outfit_count(w.avatar, &n), SKIRT_OK);
                   EXPECT_EQ(n, 2);
                   return s;
                 }});
  }
  // Writers: a directory, a path under a regular file, a FIFO's folder.
  const std::vector<PathCase> bad_outputs = {
      {"path is a directory", w.folder, IO},
      {"path under a regular file", w.under_file, IO},
      {"path in a missing folder", w.missing + "/x/y.out", IO},
  };
  path_rows("skirt_avatar_save", bad_outputs, [&w](const char* p) { return skirt_avatar_save(w.avatar, p); });
  r.push_back({"skirt_avatar_save", "NULL avatar", A,
               [&w] { return skirt_avatar_save(nullptr, (w.dir / "a.avatar").string().c_str()); }, "avatar"});
  path_rows("skirt_avatar_load", bad_inputs, [](const char* p) {
    skirt_avatar* a = nullptr;
    const skirt_status s = skirt_avatar_load(p, &a);
    EXPECT_EQ(a, nullptr);
    skirt_avatar_destroy(a);
    return s;
  });
  r.push_back({"skirt_avatar_load", "NULL out", A, [&w] { return skirt_avatar_load(w.garbage.c_str(), nullptr); },
               "out is NULL"});
  r.push_back({"skirt_avatar_destroy", "NULL", SKIRT_OK, ok([] { skirt_avatar_destroy(nullptr); })});
  r.push_back({"skirt_avatar_body", "NULL avatar", A,
               [] {
                 skirt_body* b = nullptr;
                 return skirt_avatar_body(nullptr, &b);
               },
               "avatar"});
  r.push_back(
      {"skirt_avatar_body", "NULL out", A, [&w] { return skirt_avatar_body(w.avatar, nullptr); }, "out is NULL"});
  r.push_back({"skirt_avatar_num_points", "NULL avatar", A,
               [] {
                 int32_t n = 0;
                 return skirt_avatar_num_points(nullptr, &n);
               },
               "avatar"});
  r.push_back({"skirt_avatar_num_points", "NULL count", A, [&w] { return skirt_avatar_num_points(w.avatar, nullptr); },
               "count is NULL"});
  struct AnimCase {
    const char* what;
    bool ctx, avatar, poses, points, normals;
    int32_t frames;
    size_t capacity_frames;
    float bad_pose, bad_trans;
    skirt_status expect;
    const char* message;
  };
  const std::vector<AnimCase> anim_cases = {
      {"NULL context", false, true, true, true, true, 1, 1, 0, 0, A, "context"},
      {"NULL avatar", true, false, true, true, true, 1, 1, 0, 0, A, "avatar"},
      {"NULL poses", true, true, false, true, true, 1, 1, 0, 0, A, "poses is NULL"},
      {"NULL points", true, true, true, false, true, 1, 1, 0, 0, A, "points is NULL"},
      {"NULL normals", true, true, true, true, false, 1, 1, 0, 0, A, "normals is NULL"},
      {"0 frames", true, true, true, true, true, 0, 1, 0, 0, S, "frames"},
      {"negative frames", true, true, true, true, true, -1, 1, 0, 0, S, "frames"},
      {"INT32_MAX frames, small buffer", true, true, true, true, true, INT32_MAX, 1, 0, 0, S, "buffers hold"},
      {"too-small buffer", true, true, true, true, true, 2, 1, 0, 0, S, "buffers hold"},
      {"NaN pose", true, true, true, true, true, 1, 1, kNaN, 0, VAL, "NaN"},
      {"-Inf pose", true, true, true, true, true, 1, 1, -kInf, 0, VAL, "NaN"},
      {"Inf translation", true, true, true, true, true, 1, 1, 0, kInf, VAL, "NaN"},
  };
  for (const auto& c : anim_cases) {
    r.push_back({"skirt_avatar_animate", c.what, c.expect,
                 [&w, c, J, N] {
                   const int32_t f = std::max(1, std::min(c.frames, 2));
                   auto p = poses(f, J, c.bad_pose);
                   std::vector<float> t(3 * size_t(f), 0.f), xs(c.capacity_frames * N * 3), ns(xs.size());
                   if (c.bad_trans != 0) t[0] = c.bad_trans;
                   return skirt_avatar_animate(
                       c.ctx ? w.ctx : nullptr, c.avatar ? w.avatar : nullptr, w.body, c.poses ? p.data() : nullptr,
                       t.data(), c.frames, c.points ? xs.data() : nullptr, c.normals ? ns.data() : nullptr, xs.size());
                 },
                 c.message});
    r.push_back({"skirt_avatar_animate_upsampled", c.what, c.expect,
                 [&w, c, J] {
                   const int32_t f = std::max(1, std::min(c.frames, 2));
                   auto p = poses(f, J, c.bad_pose);
                   int32_t M = 0;
                   EXPECT_EQ(skirt_avatar_upsampled_max_points(w.avatar, nullptr, &M), SKIRT_OK);
                   std::vector<float> t(3 * size_t(f), 0.f), xs(c.capacity_frames * M * 3), ns(xs.size());
                   std::vector<int32_t> counts(f);
                   if (c.bad_trans != 0) t[0] = c.bad_trans;
                   return skirt_avatar_animate_upsampled(c.ctx ? w.ctx : nullptr, c.avatar ? w.avatar : nullptr,
                                                         nullptr, c.poses ? p.data() : nullptr, t.data(), c.frames,
                                                         nullptr, c.points ? xs.data() : nullptr,
                                                         c.normals ? ns.data() : nullptr, xs.size(), counts.data());
                 },
                 c.message});
    if (c.bad_pose != 0 || c.bad_trans != 0 || c.capacity_frames != 1 || c.frames > 1) continue;
    r.push_back({"skirt_avatar_animate_cl", c.what, c.expect,
                 [&w, c, J] {
                   auto p = poses(1, J);
                   // Host pointers stand in for cl_mem: every row fails before they are used.
                   int dummy = 0;
                   return skirt_avatar_animate_cl(c.ctx ? w.ctx : nullptr, c.avatar ? w.avatar : nullptr, w.body,
                                                  c.poses ? p.data() : nullptr, nullptr, c.frames,
                                                  c.points ? &dummy : nullptr, c.normals ? &dummy : nullptr);
                 },
                 c.message});
  }
  r.push_back({"skirt_avatar_animate_upsampled", "NULL counts", A,
               [&w, J] {
                 auto p = poses(1, J);
                 std::vector<float> xs(3), ns(3);
                 return skirt_avatar_animate_upsampled(w.ctx, w.avatar, nullptr, p.data(), nullptr, 1, nullptr,
                                                       xs.data(), ns.data(), xs.size(), nullptr);
               },
               "counts is NULL"});
  r.push_back({"skirt_upsample_options_init", "NULL", SKIRT_OK, ok([] { skirt_upsample_options_init(nullptr); })});
  struct UpCase {
    const char* what;
    std::function<void(skirt_upsample_options&)> edit;
    skirt_status expect;
    const char* message;
  };
  for (const UpCase& c : std::vector<UpCase>{
           {"struct_size 0", [](skirt_upsample_options& o) { o.struct_size = 0; }, A, "struct_size"},
           {"struct_size too small",
            [](skirt_upsample_options& o) { o.struct_size = sizeof(skirt_upsample_options) - 1; }, A, "struct_size"},
           {"struct_size larger (newer caller)", [](skirt_upsample_options& o) { o.struct_size = kHuge; }, SKIRT_OK,
            ""},
           {"negative loops", [](skirt_upsample_options& o) { o.loops = -1; }, A, "loops"},
           {"9 loops", [](skirt_upsample_options& o) { o.loops = 9; }, A, "loops"},
           {"negative samples", [](skirt_upsample_options& o) { o.samples = -5; }, A, "samples"},
           {"INT32_MAX samples", [](skirt_upsample_options& o) { o.samples = INT32_MAX; }, A, "samples"},
       }) {
    r.push_back({"skirt_avatar_upsampled_max_points", c.what, c.expect,
                 [&w, c] {
                   skirt_upsample_options o;
                   skirt_upsample_options_init(&o);
                   c.edit(o);
                   int32_t m = 0;
                   return skirt_avatar_upsampled_max_points(w.avatar, &o, &m);
                 },
                 c.message});
    if (c.expect == SKIRT_OK) continue;
    r.push_back({"skirt_avatar_animate_upsampled", c.what, c.expect,
                 [&w, c, J] {
                   skirt_upsample_options o;
                   skirt_upsample_options_init(&o);
                   c.edit(o);
                   auto p = poses(1, J);
                   std::vector<float> xs(3), ns(3);
                   int32_t count = 0;
                   return skirt_avatar_animate_upsampled(w.ctx, w.avatar, nullptr, p.data(), nullptr, 1, &o, xs.data(),
                                                         ns.data(), xs.size(), &count);
                 },
                 c.message});
  }
  r.push_back({"skirt_avatar_upsampled_max_points", "NULL avatar", A,
               [] {
                 int32_t m = 0;
                 return skirt_avatar_upsampled_max_points(nullptr, nullptr, &m);
               },
               "avatar"});
  r.push_back({"skirt_avatar_upsampled_max_points", "NULL count", A,
               [&w] { return skirt_avatar_upsampled_max_points(w.avatar, nullptr, nullptr); }, "count is NULL"});

  // ---- metrics
  r.push_back({"skirt_metrics_init", "NULL", SKIRT_OK, ok([] { skirt_metrics_init(nullptr); })});
  struct MetricCase {
    const char* what;
    int null_arg;  // 0: none, 1..5: pred points, pred normals, scan points, scan normals, out; 6: NULL context
    size_t np, ns;
    int bad_input;  // 1..4 as null_arg: which array gets a NaN/Inf
    float bad;
    uint32_t size;
    skirt_status expect;
    const char* message;
  };
  const uint32_t ms = sizeof(skirt_metrics);
  for (const MetricCase& c : std::vector<MetricCase>{
           {"NULL pred_points", 1, 40, 40, 0, 0, ms, A, "pred_points is NULL"},
           {"NULL pred_normals", 2, 40, 40, 0, 0, ms, A, "pred_normals is NULL"},
           {"NULL scan_points", 3, 40, 40, 0, 0, ms, A, "scan_points is NULL"},
           {"NULL scan_normals", 4, 40, 40, 0, 0, ms, A, "scan_normals is NULL"},
           {"NULL out", 5, 40, 40, 0, 0, ms, A, "out is NULL"},
           {"NULL context", 6, 40, 40, 0, 0, ms, A, "context"},
           {"0 predicted points", 0, 0, 40, 0, 0, ms, S, "at least one point"},
           {"0 scan points", 0, 40, 0, 0, 0, ms, S, "at least one point"},
           {"huge count", 0, SIZE_MAX / 2, 40, 0, 0, ms, S, "too many"},
           {"struct_size 0", 0, 40, 40, 0, 0, 0, A, "struct_size"},
           {"struct_size too small", 0, 40, 40, 0, 0, ms - 1, A, "struct_size"},
           {"struct_size larger (newer caller)", 0, 40, 40, 0, 0, kHuge, SKIRT_OK, ""},
           {"Inf predicted normal", 0, 40, 40, 2, kInf, ms, VAL, "pred_normals"},
           {"NaN scan point", 0, 40, 40, 3, kNaN, ms, VAL, "scan_points"},
           {"-Inf predicted point", 0, 40, 40, 1, -kInf, ms, VAL, "pred_points"},
           {"NaN scan normal", 0, 40, 40, 4, kNaN, ms, VAL, "scan_normals"},
       })
    r.push_back({"skirt_metrics_compute", c.what, c.expect,
                 [&w, c] {
                   auto pp = cloud(40, c.bad_input == 1 ? c.bad : 0), pn = normals(40, c.bad_input == 2 ? c.bad : 0);
                   auto sp = cloud(40, c.bad_input == 3 ? c.bad : 0, 11),
                        sn = normals(40, c.bad_input == 4 ? c.bad : 0);
                   auto m = with_size<skirt_metrics>(skirt_metrics_init, c.size);
                   return skirt_metrics_compute(
                       c.null_arg == 6 ? nullptr : w.ctx, c.null_arg == 1 ? nullptr : pp.data(),
                       c.null_arg == 2 ? nullptr : pn.data(), c.np, c.null_arg == 3 ? nullptr : sp.data(),
                       c.null_arg == 4 ? nullptr : sn.data(), c.ns, c.null_arg == 5 ? nullptr : &m);
                 },
                 c.message});

  // ---- points: rendering and files
  r.push_back({"skirt_render_options_init", "NULL", SKIRT_OK, ok([] { skirt_render_options_init(nullptr); })});
  struct RenderCase {
    const char* what;
    std::function<void(skirt_render_options&)> edit;
    size_t count;
    float bad_point, bad_normal;
    skirt_status expect;
    const char* message;
  };
  const std::vector<RenderCase> render_cases = {
      {"struct_size 0", [](skirt_render_options& o) { o.struct_size = 0; }, 50, 0, 0, A, "struct_size"},
      // Callers built before local_spacing pass the older, shorter size: below that is too small.
      {"struct_size too small",
       [](skirt_render_options& o) { o.struct_size = offsetof(skirt_render_options, local_spacing) - 1; }, 50, 0, 0, A,
       "struct_size"},
      {"width 0", [](skirt_render_options& o) { o.width = 0; }, 50, 0, 0, A, "image size"},
      {"huge height", [](skirt_render_options& o) { o.height = INT32_MAX; }, 50, 0, 0, A, "image size"},
      {"NaN yaw", [](skirt_render_options& o) { o.yaw_degrees = kNaN; }, 50, 0, 0, A, "yaw"},
      {"Inf yaw", [](skirt_render_options& o) { o.yaw_degrees = kInf; }, 50, 0, 0, A, "yaw"},
      {"0 points", [](skirt_render_options&) {}, 0, 0, 0, S, "no points"},
      {"huge count", [](skirt_render_options&) {}, SIZE_MAX / 2, 0, 0, S, "too many"},
      {"NaN point", [](skirt_render_options&) {}, 50, kNaN, 0, VAL, "NaN"},
      {"Inf point", [](skirt_render_options&) {}, 50, kInf, 0, VAL, "NaN"},
      {"NaN normal", [](skirt_render_options&) {}, 50, 0, kNaN, VAL, "NaN"},
  };
  for (const auto& c : render_cases) {
    r.push_back({"skirt_render_points", c.what, c.expect,
                 [c] {
                   skirt_render_options o;
                   skirt_render_options_init(&o);
                   o.width = o.height = 32;
                   c.edit(o);
                   auto p = cloud(50, c.bad_point), n = normals(50, c.bad_normal);
                   std::vector<uint8_t> rgba(32 * 32 * 4);
                   return skirt_render_points(p.data(), n.data(), c.count, &o, rgba.data(), rgba.size());
                 },
                 c.message});
    r.push_back({"skirt_render_png", c.what, c.expect,
                 [&w, c] {
                   skirt_render_options o;
                   skirt_render_options_init(&o);
                   o.width = o.height = 32;
                   c.edit(o);
                   auto p = cloud(50, c.bad_point), n = normals(50, c.bad_normal);
                   return skirt_render_png(p.data(), n.data(), c.count, &o, (w.dir / "r.png").string().c_str());
                 },
                 c.message});
  }
  r.push_back({"skirt_render_points", "NULL points", A,
               [] {
                 std::vector<uint8_t> rgba(512 * 512 * 4);
                 return skirt_render_points(nullptr, nullptr, 10, nullptr, rgba.data(), rgba.size());
               },
               "points is NULL"});
  r.push_back({"skirt_render_points", "NULL rgba", A,
               [] {
                 auto p = cloud(10);
                 return skirt_render_points(p.data(), nullptr, 10, nullptr, nullptr, 0);
               },
               "rgba is NULL"});
  r.push_back({"skirt_render_points", "too-small buffer", S,
               [] {
                 auto p = cloud(10);
                 std::vector<uint8_t> rgba(100);
                 return skirt_render_points(p.data(), nullptr, 10, nullptr, rgba.data(), rgba.size());
               },
               "rgba buffer holds"});
  path_rows("skirt_render_png", bad_outputs, [](const char* p) {
    auto pts = cloud(10);
    skirt_render_options o;
    skirt_render_options_init(&o);
    o.width = o.height = 16;
    return skirt_render_png(pts.data(), nullptr, 10, &o, p);
  });
  path_rows("skirt_ply_read", bad_inputs, [](const char* p) {
    size_t n = 0;
    return skirt_ply_read(p, nullptr, nullptr, 0, &n, nullptr);
  });
  const std::string ply = (w.dir / "ten.ply").string();
  r.push_back({"skirt_ply_read", "NULL count", A,
               [ply] {
                 auto p = cloud(10);
                 EXPECT_EQ(skirt_ply_write(ply.c_str(), p.data(), nullptr, 10), SKIRT_OK);
                 return skirt_ply_read(ply.c_str(), nullptr, nullptr, 0, nullptr, nullptr);
               },
               "count is NULL"});
  r.push_back({"skirt_ply_read", "too-small buffer", S,
               [ply] {
                 auto p = cloud(10);
                 EXPECT_EQ(skirt_ply_write(ply.c_str(), p.data(), nullptr, 10), SKIRT_OK);
                 std::vector<float> out(29);
                 size_t n = 0;
                 return skirt_ply_read(ply.c_str(), out.data(), nullptr, out.size(), &n, nullptr);
               },
               "buffers hold"});
  path_rows("skirt_ply_write", bad_outputs, [](const char* p) {
    auto pts = cloud(10);
    return skirt_ply_write(p, pts.data(), nullptr, 10);
  });
  r.push_back({"skirt_ply_write", "NULL points", A,
               [ply] { return skirt_ply_write(ply.c_str(), nullptr, nullptr, 10); }, "points is NULL"});
  r.push_back({"skirt_ply_write", "huge count", S,
               [ply] {
                 auto p = cloud(10);
                 return skirt_ply_write(ply.c_str(), p.data(), nullptr, SIZE_MAX / 2);
               },
               "too many"});
  r.push_back({"skirt_ply_write", "NaN point", VAL,
               [ply] {
                 auto p = cloud(10, kNaN);
                 return skirt_ply_write(ply.c_str(), p.data(), nullptr, 10);
               },
               "NaN"});
  r.push_back({"skirt_ply_write", "Inf normal", VAL,
               [ply] {
                 auto p = cloud(10), n = normals(10, kInf);
                 return skirt_ply_write(ply.c_str(), p.data(), n.data(), 10);
               },
               "NaN"});

  // ---- motion
  std::vector<PathCase> motion_inputs = bad_inputs;
  motion_inputs.push_back({"a directory named .bvh", w.folder + ".bvh", IO});
  motion_inputs.push_back({"a garbage .bvh", w.garbage + ".bvh", FMT});
  fs::create_directories(w.folder + ".bvh");
  fs::copy_file(w.garbage, w.garbage + ".bvh", fs::copy_options::overwrite_existing);
  path_rows("skirt_motion_load", motion_inputs, [&w](const char* p) {
    int32_t f = 0;
    return skirt_motion_load(w.body, p, 1, 0, nullptr, nullptr, 0, &f);
  });
  r.push_back({"skirt_motion_load", "NULL body", A,
               [&w] {
                 int32_t f = 0;
                 return skirt_motion_load(nullptr, w.garbage.c_str(), 1, 0, nullptr, nullptr, 0, &f);
               },
               "body"});
  r.push_back({"skirt_motion_load", "NULL frames", A,
               [&w] { return skirt_motion_load(w.body, w.garbage.c_str(), 1, 0, nullptr, nullptr, 0, nullptr); },
               "frames is NULL"});
  for (const int32_t stride : {0, -1, INT32_MIN})
    r.push_back({"skirt_motion_load", "stride < 1", A,
                 [&w, stride] {
                   int32_t f = 0;
                   return skirt_motion_load(w.body, w.garbage.c_str(), stride, 0, nullptr, nullptr, 0, &f);
                 },
                 "stride"});

  // Body-region metrics: the init with NULL, names of out-of-range regions.
  r.push_back({"skirt_region_metrics_init", "NULL", SKIRT_OK, ok([] { skirt_region_metrics_init(nullptr); })});
  r.push_back({"skirt_region_name", "out-of-range regions", SKIRT_OK, ok([] {
                 for (const int32_t v : {-1, SKIRT_REGION_COUNT, 64, INT32_MAX, INT32_MIN})
                   EXPECT_EQ(skirt_region_name(v), nullptr) << v;  // the header's promise
                 EXPECT_STREQ(skirt_region_name(0), "torso");
               })});
  // Meshes (skirt_points_to_mesh and its handle): NULL handles and outputs, too few or NaN points.
  r.push_back({"skirt_mesh_options_init", "NULL", SKIRT_OK, ok([] { skirt_mesh_options_init(nullptr); })});
  r.push_back({"skirt_mesh_destroy", "NULL", SKIRT_OK, ok([] { skirt_mesh_destroy(nullptr); })});
  {
    static const std::vector<float> pts = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
    static const std::vector<float> nrm = {0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0};
    r.push_back({"skirt_points_to_mesh", "NULL context", A, [] {
                   skirt_mesh* m = nullptr;
                   return skirt_points_to_mesh(nullptr, pts.data(), nrm.data(), 5, nullptr, &m);
                 }});
    r.push_back({"skirt_points_to_mesh", "NULL out", A,
                 [&w] { return skirt_points_to_mesh(w.ctx, pts.data(), nrm.data(), 5, nullptr, nullptr); }});
    r.push_back({"skirt_points_to_mesh", "NULL normals", A, [&w] {
                   skirt_mesh* m = nullptr;
                   return skirt_points_to_mesh(w.ctx, pts.data(), nullptr, 5, nullptr, &m);
                 }});
    r.push_back({"skirt_points_to_mesh", "3 points", A, [&w] {
                   skirt_mesh* m = nullptr;
                   return skirt_points_to_mesh(w.ctx, pts.data(), nrm.data(), 3, nullptr, &m);
                 }});
    r.push_back({"skirt_points_to_mesh", "NaN point", VAL, [&w] {
                   std::vector<float> p = pts;
                   p[4] = kNaN;
                   skirt_mesh* m = nullptr;
                   return skirt_points_to_mesh(w.ctx, p.data(), nrm.data(), 5, nullptr, &m);
                 }});
  }
  r.push_back({"skirt_mesh_size", "NULL mesh", A, [] {
                 size_t v = 0, f = 0;
                 return skirt_mesh_size(nullptr, &v, &f);
               }});
  r.push_back({"skirt_mesh_vertices", "NULL mesh", A, [] {
                 float p[3], n[3];
                 return skirt_mesh_vertices(nullptr, p, n, 3);
               }});
  r.push_back({"skirt_mesh_faces", "NULL mesh", A, [] {
                 int32_t f[3];
                 return skirt_mesh_faces(nullptr, f, 3);
               }});
  r.push_back({"skirt_mesh_write", "NULL mesh", A, [] { return skirt_mesh_write(nullptr, "/tmp/x.ply"); }});
  r.push_back(
      {"skirt_mesh_render_png", "NULL mesh", A, [] { return skirt_mesh_render_png(nullptr, nullptr, "/tmp/x.png"); }});
  return r;
}

TEST_F(CapiMisuseTable, EveryRowGivesItsStatusAndAMessage) {
  const auto table = rows();
  for (const Row& row : table) {
    SCOPED_TRACE(std::string(row.fn) + ": " + row.what);
    const skirt_status s = row.call();
    const std::string msg = skirt_last_error();
    EXPECT_EQ(s, row.expect) << skirt_status_string(s) << ": " << msg;
    if (row.expect != SKIRT_OK && s == row.expect) {
      EXPECT_FALSE(msg.empty()) << "a failure must leave a message";
      EXPECT_NE(msg.find(row.message), std::string::npos) << "message lacks '" << row.message << "': " << msg;
      EXPECT_EQ(msg.find("internal error"), std::string::npos) << msg;
    }
  }
  RecordProperty("rows", std::to_string(table.size()));
}

// Every function declared in skirt.h has rows above (the evaluate entry points are covered in
// test_capi_avatar.cpp, whose evaluation API is being extended elsewhere).
TEST_F(CapiMisuseTable, EveryHeaderFunctionHasRows) {
  const std::string header = skirt::test::slurp(SKIRT_HEADER);
  ASSERT_FALSE(header.empty()) << SKIRT_HEADER;
  std::set<std::string> declared, covered;
  const std::regex decl(R"(SKIRT_API[^;(]*?\b(skirt_[a-z0-9_]+)\s*\()");
  for (auto it = std::sregex_iterator(header.begin(), header.end(), decl); it != std::sregex_iterator(); ++it)
    declared.insert((*it)[1]);
  EXPECT_GE(declared.size(), 60u);
  for (const Row& row : rows()) covered.insert(row.fn);
  for (const std::string& fn : declared) {
    if (fn.find("evaluate") != std::string::npos) continue;
    EXPECT_TRUE(covered.count(fn)) << fn << " has no misuse rows";
  }
  for (const std::string& fn : covered) EXPECT_TRUE(declared.count(fn)) << fn << " is not in skirt.h";
}

}  // namespace
