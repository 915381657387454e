// common.cpp: device flags and the progress bar shared by the CLI's subcommands.
#include <unistd.h>

#include <algorithm>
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

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)), start_(now()), tty_(isatty(2) != 0) {}

void ProgressBar::update(double f, const std::string& message, const std::string& stage) {
  f = f < 0 ? 0 : f > 1 ? 1 : f;
  const double t = now(), el = t - start_;
  const int decile = static_cast<int>(f * 10 + 1e-9);
  if (tty_) {
    if (last_draw_ >= 0 && t - last_draw_ < 0.1 && f < 1) return;
    last_draw_ = t;
  } else {
    const bool first = last_line_<0, new_stage = stage != stage_, new_decile = decile> last_decile_;
    if (!first && !new_stage && !new_decile && t - last_line_ < 30) return;
    last_line_ = t;
  }
  last_decile_ = std::max(last_decile_, decile);
  stage_ = stage;
  char eta[32] = "--";
  if (f >= 0.01 && f < 1) std::snprintf(eta, sizeof eta, "%.0fs", el / f * (1 - f));
  if (f >= 1) std::snprintf(eta, sizeof eta, "0s");
  if (tty_) {
    const int width = 24, fill = static_cast<int>(f * width + 0.5);
    std::string bar(fill, '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r\033[K%-12s [%s] %5.1f%%  %.0fs, ETA %s  %s", label_.c_str(), bar.c_str(), 100 * f, el, eta,
                 message.c_str());
  } else {
    std::fprintf(stderr, "%-12s %5.1f%%  %.0fs, ETA %s  %s\n", label_.c_str(), 100 * f, el, eta, message.c_str());
  }
  std::fflush(stderr);
}

void ProgressBar::done(const std::string& message) {
  std::fprintf(stderr, "%s%-12s done in %.1fs  %s\n", tty_ ? "\r\033[K" : "", label_.c_str(), now() - start_,
               message.c_str());
}

int progress_to_bar(const char* stage, double fraction, const char* message, void* user) {
  static_cast<ProgressBar*>(user)->update(fraction, std::string(stage) + " " + message, stage);
  return 0;
}

void make_folder(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (!std::filesystem::is_directory(path)) throw std::runtime_error("cannot create the folder " + path);
}

}  // namespace cli
