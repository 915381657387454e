// commands.hpp: the skirt CLI's subcommands; each registers its options on a CLI11 app and runs
// through the public C++ wrapper (skirt.hpp) only.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "skirt.hpp"

namespace cli {

// Device choice shared by every subcommand (--platform, --device, --cache-dir).
struct DeviceFlags {
  int platform = -1;
  std::string device;  // index or name substring
  std::string cache_dir;
  void add(CLI::App& app);
  skirt::ContextOptions options() const;
};

// Mesh options (skirt mesh, animate --mesh): the C API's options plus, for animate, the switch.
struct MeshFlags {
  bool enabled = false;
  skirt::MeshOptions options;
  void add(CLI::App& app, bool with_switch);
};

// Each registers a subcommand whose callback sets `run` (returning the process exit code).
void add_info(CLI::App& root, std::function<int()>& run);
void add_tune(CLI::App& root, std::function<int()>& run);
void add_synth(CLI::App& root, std::function<int()>& run);
void add_train(CLI::App& root, std::function<int()>& run);
void add_animate(CLI::App& root, std::function<int()>& run);
void add_eval(CLI::App& root, std::function<int()>& run);
void add_render(CLI::App& root, std::function<int()>& run);
void add_demo(CLI::App& root, std::function<int()>& run);
void add_mesh(CLI::App& root, std::function<int()>& run);
void add_fit(CLI::App& root, std::function<int()>& run);
void add_outfits(CLI::App& root, std::function<int()>& run);

// Progress callback for the C API that drives a ProgressBar passed as `user`.
int progress_to_bar(const char* stage, double fraction, const char* message, void* user);
// Creates a folder (and parents); throws std::runtime_error with the path when it cannot.
void make_folder(const std::string& path);

// Progress on stderr with one time estimate: the ETA is elapsed * (1 - f) / f, so callers pass the
// share of the job's time done (training's fraction already is one, over all its stages). On a
// terminal, a bar redrawn in place (at most 10 times a second); elsewhere (logs, CI) plain lines:
// one per 10 % of progress, per change of `stage`, or per 30 s, whichever comes first.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  void update(double fraction, const std::string& message, const std::string& stage = "");
  void done(const std::string& message);

 private:
  std::string label_, stage_;
  double start_, last_draw_ = -1, last_line_ = -1;
  int last_decile_ = -1;
  bool tty_;
};

}  // namespace cli
