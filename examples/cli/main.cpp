// main.cpp: the `skirt` command line: one binary, one subcommand per job. Uses the public C++
// wrapper only; errors are printed as the library words them, with a non-zero exit code.
#include <cstdio>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"skirt: learn animatable avatars of people in clothing (SkiRT) on any OpenCL device"};
  app.require_subcommand(1);
  app.set_version_flag("--version", skirt::version());
  std::function<int()> run;
  cli::add_info(app, run);
  cli::add_tune(app, run);
  cli::add_synth(app, run);
  cli::add_train(app, run);
  cli::add_animate(app, run);
  cli::add_fit(app, run);
  cli::add_outfits(app, run);
  cli::add_eval(app, run);
  cli::add_render(app, run);
  cli::add_mesh(app, run);
  cli::add_demo(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return run ? run() : 0;
  } catch (const skirt::ApiError& e) {
    std::fprintf(stderr, "skirt: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "skirt: error: %s\n", e.what());
    return 1;
  }
}
