// cmd_info.cpp: `skirt info`: platforms and devices with driver versions, the GEMM tuning in use, and
// a GEMM self-test with its GFLOP/s.
#include <cstdio>

#include "commands.hpp"

namespace cli {

void add_info(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("info", "list OpenCL devices, the GEMM tuning in use, and run a GEMM self-test");
  static DeviceFlags flags;
  static bool json = false, no_selftest = false;
  static uint64_t m = 50048, n = 256, k = 256;
  flags.add(*app);
  app->add_flag("--json", json, "print the context description as JSON");
  app->add_flag("--no-selftest", no_selftest, "skip the GEMM self-test");
  app->add_option("--m", m, "self-test points (default 50048 = 50,000 padded to 128)");
  app->add_option("--n", n, "self-test output channels");
  app->add_option("--k", k, "self-test input channels");
  app->callback([&run] {
    run = [] {
      std::printf("skirt %s\n\nOpenCL devices:\n", skirt::version().c_str());
      const auto devs = skirt::devices();
      if (devs.empty()) {
        std::fprintf(stderr,
                     "no OpenCL device found: install pocl-opencl-icd (apt-get install pocl-opencl-icd) or "
                     "your GPU vendor's OpenCL driver\n");
        return 2;
      }
      for (const auto& d : devs)
        std::printf(
            "  platform %d device %d: %s\n    platform: %s | %s\n    driver %s, %s, %u compute units, %llu MiB\n",
            d.platform_index, d.device_index, d.device_name, d.platform_name, d.platform_version, d.driver_version,
            d.device_version, d.compute_units, static_cast<unsigned long long>(d.global_mem_bytes >> 20));
      skirt::Context ctx(flags.options());
      const auto d = ctx.device();
      std::printf("\nselected: platform %d device %d: %s\n", d.platform_index, d.device_index, d.device_name);
      const std::string info = ctx.info_json();
      if (json) {
        std::printf("%s\n", info.c_str());
      } else {
        // Pull the tuning lines out of the JSON without a JSON parser: the CLI stays dependency-light.
        auto field = [&](const std::string& key) {
          const auto p = info.find("\"" + key + "\": \"");
          if (p == std::string::npos) return std::string("?");
          const auto s = p + key.size() + 5;
          return info.substr(s, info.find('"', s) - s);
        };
        std::printf("GEMM tuning entry: %s (%s)\n", field("entry").c_str(), field("source").c_str());
        const auto x = info.find("\"Xgemm\": {");
        if (x != std::string::npos) {
          std::string params = info.substr(x + 10, info.find('}', x) - x - 10);
          std::string flat;
          for (char c : params)
            if (c != '\n' && c != ' ' && c != '"') flat += c;
          std::printf("Xgemm parameters in force: %s\n", flat.c_str());
        }
        std::printf("cache folder: %s\n", field("dir").empty() ? "(off)" : field("dir").c_str());
      }
      if (!no_selftest) {
        std::fprintf(stderr, "GEMM self-test %llux%llux%llu (first run compiles kernels: ~10 s on a cold cache)...\n",
                     static_cast<unsigned long long>(m), static_cast<unsigned long long>(n),
                     static_cast<unsigned long long>(k));
        const auto r = ctx.gemm_selftest(m, n, k, 5);
        std::printf(
            "GEMM self-test: Y[%llu x %llu] = X[%llu x %llu] W: %.1f GFLOP/s (median %.2f ms, %s path), max "
            "relative error %.2e: %s\n",
            static_cast<unsigned long long>(r.m), static_cast<unsigned long long>(r.n),
            static_cast<unsigned long long>(r.m), static_cast<unsigned long long>(r.k), r.gflops, r.seconds * 1e3,
            r.path, r.max_rel_error, r.max_rel_error < 1e-5 ? "PASS" : "FAIL");
        if (r.max_rel_error >= 1e-5) return 1;
      }
      return 0;
    };
  });
}

}  // namespace cli
