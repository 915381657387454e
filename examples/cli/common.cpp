// common.cpp: device flags and the progress bar shared by the CLI's subcommands.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "commands.hpp"

namespace cli {

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

void DeviceFlags::add(CLI::App& app) {
  app.add_option("--platform", platform, "OpenCL platform index (default: any; env SKIRT_PLATFORM)");
  app.add_option("--device", device, "device index within the platform, or a name substring (env SKIRT_DEVICE)");
  app.add_option("--cache-dir", cache_dir, "program/tuning cache folder, or 'off' (env SKIRT_CACHE_DIR)");
}

skirt::ContextOptions DeviceFlags::options() const {
  skirt::ContextOptions o;
  o.platform_index = platform;
  if (!device.empty()) {
    char* end = nullptr;
    const long idx = std::strtol(device.c_str(), &end, 10);
    if (end && *end == '\0')
      o.device_index = static_cast<int32_t>(idx);
    else
      o.device_name = device.c_str();
  }
  if (!cache_dir.empty()) o.cache_dir = cache_dir.c_str();
  return o;
}

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)), start_(now()) {}

void ProgressBar::update(double f, const std::string& message) {
  f = f < 0 ? 0 : f > 1 ? 1 : f;
  const double el = now() - start_;
  // Not a terminal (CI logs): one line every 5 % at most.
  static thread_local double last_logged = -1;
  if (!isatty(2)) {
    if (f < 1.0 && f >= last_logged && f - last_logged < 0.05 && last_logged >= 0) return;
    last_logged = f;
  }
  const int width = 30, fill = static_cast<int>(f * width + 0.5);
  std::string bar(fill, '#');
  bar.resize(width, '.');
  char eta[32] = "--";
  if (f > 0.01) std::snprintf(eta, sizeof eta, "%.0fs", el / f * (1 - f));
  std::fprintf(stderr, "%s%-10s [%s] %5.1f%%  ETA %-6s %s", isatty(2) ? "\r\033[K" : "", label_.c_str(), bar.c_str(),
               100 * f, eta, message.c_str());
  if (!isatty(2)) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

void ProgressBar::done(const std::string& message) {
  std::fprintf(stderr, "%s%-10s done in %.1fs  %s\n", isatty(2) ? "\r\033[K" : "", label_.c_str(), now() - start_,
               message.c_str());
}

int progress_to_bar(const char* stage, double fraction, const char* message, void* user) {
  static_cast<ProgressBar*>(user)->update(fraction, std::string(stage) + " " + message);
  return 0;
}

void make_folder(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (!std::filesystem::is_directory(path)) throw std::runtime_error("cannot create the folder " + path);
}

}  // namespace cli
