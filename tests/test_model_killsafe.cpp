// test_model_killsafe.cpp: `skirt train --checkpoints` killed with SIGKILL at seeded random moments and
// inside checkpoint and avatar writes (the SKIRT_TEST_KILL_IN_WRITE hook of write_file_atomic), resumed
// each time: every resume starts at the newest checkpoint, no file in the folder is ever partial (each
// one loads or is refused with an Error), stale temp files are cleaned, the final avatar matches an
// uninterrupted run; and a checkpoint folder that is replaced by a file or deleted mid-run stops
// training with a clear message, keeping the last good checkpoint.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "bounded_child.hpp"
#include "model/avatar.hpp"
#include "model/trainer.hpp"
#include "test_support.hpp"

#ifndef SKIRT_CLI
#error "SKIRT_CLI (the path of the skirt command) must be defined"
#endif

namespace fs = std::filesystem;
using namespace skirt;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// A run of the skirt command: stdout and stderr go to `log`; `env` ("NAME=value") is added.
struct Child {
  pid_t pid = -1;
  std::string log;
};

Child start(const std::vector<std::string>& args, const std::string& log, const std::string& env = "") {
  Child r;
  r.log = log;
  r.pid = ::fork();
  if (r.pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, 1), ::dup2(fd, 2);
    if (!env.empty()) ::putenv(const_cast<char*>(env.c_str()));
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(SKIRT_CLI, argv.data());
    ::_exit(127);
  }
  return r;
}

// Waits at most `seconds`; returns the wait status (a timed-out child is killed and counts as a failure).
int finish(const Child& r, double seconds = 300) {
  const double t0 = now();
  int status = 0;
  while (::waitpid(r.pid, &status, WNOHANG) == 0) {
    if (now() - t0 > seconds) {
      ::kill(r.pid, SIGKILL);
      ::waitpid(r.pid, &status, 0);
      ADD_FAILURE() << "skirt did not finish within " << seconds << " s";
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return status;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

bool killed(int status) { return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL; }
bool succeeded(int status) { return WIFEXITED(status) && WEXITSTATUS(status) == 0; }

// "loads", "refused" (a skirt::Error), or how the loader died, run in a bounded child so that a crash or
// a hang in the loader is reported rather than taking the test down.
std::string load_verdict(const std::string& path, bool avatar) {
  const std::string marker = path + ".verdict";
  fs::remove(marker);
  const std::string how = test::run_bounded(
      [&] {
        std::string v;
        try {
          if (avatar)
            model::Avatar::load(path);
          else
            model::inspect_checkpoint(path);
          v = "loads";
        } catch (const Error&) {
          v = "refused";
        }
        std::ofstream(marker) << v;
        return true;
      },
      30, uint64_t(4) << 30);
  if (how != "ok") return "loader " + how;
  const std::string v = slurp(marker);
  fs::remove(marker);
  return v;
}

// The checkpoint folder's state: epochs of each stage (-1: absent) and the newest one's "resumed" list.
struct State {
  int coarse = -1, fine = -1;
  nlohmann::json resumed = nlohmann::json::array();
};

State state_of(const std::string& dir) {
  State s;
  for (const char* stage : {"coarse", "fine"}) {
    const std::string p = dir + "/" + stage + ".ckpt";
    if (!fs::exists(p)) continue;
    const model::CheckpointInfo i = model::inspect_checkpoint(p);
    (std::string(stage) == "coarse" ? s.coarse : s.fine) = i.epochs_done;
    s.resumed = i.history.value("resumed", nlohmann::json::array());
  }
  return s;
}

constexpr int kCoarseEpochs = 3, kFineEpochs = 4;

// Where a run started on `s` must resume (null: nothing to resume, or a completed coarse stage only).
nlohmann::json expected_resume(const State& s) {
  if (s.fine >= 0) return {{"stage", "fine"}, {"epoch", s.fine}};
  if (s.coarse >= 0 && s.coarse < kCoarseEpochs) return {{"stage", "coarse"}, {"epoch", s.coarse}};
  return nullptr;
}

// Every checkpoint or avatar file in `dir` either loads or is refused cleanly (complete ones must
// load); returns the temp files seen.
std::vector<std::string> check_files(const std::string& dir, const std::string& when) {
  std::vector<std::string> temps;
  if (!fs::is_directory(dir)) return temps;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const bool avatar = name.find(".avatar") != std::string::npos;
    if (!e.is_regular_file() || (!avatar && name.find(".ckpt") == std::string::npos)) continue;
    const std::string v = load_verdict(e.path().string(), avatar);
    if (name.find(".tmp.") != std::string::npos) {
      temps.push_back(name);
      EXPECT_TRUE(v == "loads" || v == "refused") << when << ": " << name << ": " << v;
    } else {
      EXPECT_EQ(v, "loads") << when << ": " << name << " (a complete file must load)";
    }
  }
  return temps;
}

struct Fixture {
  std::string root, data, config;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.root = test::temp_dir();
    x.data = x.root + "/data";
    x.config = x.root + "/tiny.json";
    std::ofstream(x.config) << R"({"scan_points": 1500, "checkpoint_every": 1,
      "coarse": {"query_res": 32, "epochs": 3, "code_dim": 16, "width": 32},
      "fine": {"query_res": 32, "epochs": 4, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
               "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 5},
      "field": {"res_xy": 24, "res_z": 10}, "batch": 2})";
    const Child r = start({"skirt", "synth", x.data, "--outfit", "short_skirt", "--train-frames", "4", "--test-frames",
                           "1", "--scan-points", "3000", "--no-bvh"},
                          x.root + "/synth.log");
    const int st = finish(r);
    EXPECT_TRUE(succeeded(st)) << slurp(r.log);
    return x;
  }();
  return f;
}

std::vector<std::string> train_args(const Fixture& f, const std::string& avatar, const std::string& ckpt) {
  return {"skirt", "train", f.data, avatar, "--config", f.config, "--checkpoints", ckpt};
}

double max_diff(const std::vector<float>& a, const std::vector<float>& b) {
  double w = 0;
  for (size_t i = 0; i < a.size(); ++i) w = std::max(w, double(std::abs(a[i] - b[i])));
  return w;
}

}  // namespace

TEST(KillSafe, SigkillAnywhereThenResumeEqualsUninterrupted) {
  const Fixture& f = fixture();
  ASSERT_TRUE(fs::exists(f.data + "/subject.json"));
  // Two uninterrupted runs: the reference and the float-atomics noise floor between two of them.
  const double t0 = now();
  Child u = start(train_args(f, f.root + "/u1.avatar", f.root + "/u1.ckpt"), f.root + "/u1.log");
  ASSERT_TRUE(succeeded(finish(u))) << slurp(u.log);
  const double T = now() - t0;
  u = start(train_args(f, f.root + "/u2.avatar", f.root + "/u2.ckpt"), f.root + "/u2.log");
  ASSERT_TRUE(succeeded(finish(u))) << slurp(u.log);
  const model::Avatar u1 = model::Avatar::load(f.root + "/u1.avatar");
  const model::Avatar u2 = model::Avatar::load(f.root + "/u2.avatar");

  const std::string out = f.root + "/k", ckpt = out + "/ckpt", avatar = out + "/k.avatar";
  fs::create_directories(out);
  // The plan: kills inside a write (deterministic: the hook dies halfway through the temp file) and at
  // seeded random moments in between, then a run to the end. A run that ends before its random kill is
  // fine: the later ones then resume from the finished checkpoints (and rewrite the avatar).
  std::mt19937 rng(20261219);
  std::uniform_real_distribution<double> when(0.1, 0.5);
  const std::vector<std::string> plan = {"coarse.ckpt:2", "random",    "random", "fine.ckpt:2",
                                         "random",        ".avatar:1", "end"};
  int kills_in_write = 0, random_kills = 0;
  for (size_t k = 0; k < plan.size(); ++k) {
    const std::string& p = plan[k];
    const State before = state_of(ckpt);
    const bool had_avatar = fs::exists(avatar);
    const bool hook = p != "random" && p != "end";
    const Child r = start(train_args(f, avatar, ckpt), out + "/run" + std::to_string(k) + ".log",
                          hook ? "SKIRT_TEST_KILL_IN_WRITE=" + p : "");
    int st;
    if (p == "random") {
      const double delay = when(rng) * T;
      const double t1 = now();
      int s2 = 0;
      while (now() - t1 < delay && ::waitpid(r.pid, &s2, WNOHANG) == 0)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      ::kill(r.pid, SIGKILL);  // harmless when it has already ended (the zombie is reaped below)
      st = finish(r);
      if (killed(st)) ++random_kills;
    } else {
      st = finish(r);
    }
    const std::string log = slurp(r.log);
    const std::string at = "step " + std::to_string(k) + " (" + p + ")";
    ASSERT_TRUE(killed(st) || succeeded(st)) << at << ": status " << st << "\n" << log;
    if (hook) {
      // The hooked write happens in this run unless its stage was already done: then it must end normally.
      const bool due = p == ".avatar:1" || (p == "coarse.ckpt:2" && before.coarse < 0) ||
                       (p == "fine.ckpt:2" && before.fine <= kFineEpochs - 2);
      if (due) {
        EXPECT_TRUE(killed(st)) << at << "\n" << log;
        ++kills_in_write;
      }
    }
    if (p == "end") ASSERT_TRUE(succeeded(st)) << log;
    const auto temps = check_files(ckpt, at);
    check_files(out, at);
    if (hook && killed(st)) {
      const std::string dir = p == ".avatar:1" ? out : ckpt;
      EXPECT_FALSE(check_files(dir, at).empty()) << at << ": the hooked write left no temp file";
      if (p == ".avatar:1" && !had_avatar) EXPECT_FALSE(fs::exists(avatar)) << at << ": an avatar file appeared";
    }
    const State after = state_of(ckpt);
    EXPECT_GE(after.coarse, before.coarse) << at;
    EXPECT_GE(after.fine, before.fine) << at;
    // A run that wrote a checkpoint or the avatar records where it resumed: it must be the newest checkpoint.
    nlohmann::json want = before.resumed;
    if (!expected_resume(before).is_null()) want.push_back(expected_resume(before));
    if (succeeded(st)) {
      const model::Avatar a = model::Avatar::load(avatar);
      EXPECT_EQ(a.meta["history"].value("resumed", nlohmann::json::array()), want) << at;
    } else if (after.coarse != before.coarse || after.fine != before.fine) {
      EXPECT_EQ(after.resumed, want) << at;
    }
  }
  EXPECT_GE(kills_in_write, 3);
  EXPECT_GE(random_kills, 1);
  // Stale temp files were cleaned by the runs that followed.
  for (const auto& e : fs::directory_iterator(ckpt))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();

  const model::Avatar a = model::Avatar::load(avatar);
  ASSERT_EQ(a.params.size(), u1.params.size());
  EXPECT_EQ(a.meta["history"]["fine"].size(), size_t(kFineEpochs));
  EXPECT_EQ(a.meta["history"]["coarse"].size(), size_t(kCoarseEpochs));
  const double noise = max_diff(u1.params, u2.params), resumed = max_diff(u1.params, a.params);
  RecordProperty("noise", std::to_string(noise));
  RecordProperty("resumed", std::to_string(resumed));
  RecordProperty("uninterrupted_seconds", std::to_string(T));
  // As ModelTrain.ResumedEqualsUninterrupted: a resume that lost state differs by O(0.1); bit for bit
  // on a deterministic runtime (ctest's test_model_killsafe_exact; the CLI children inherit its env).
  test::expect_resume_matches(resumed, noise, 2e-2, "parameters");
}

// The checkpoint folder replaced by a regular file (how to make it unwritable as root, where
// permissions do not stop writes), or deleted, after the first checkpoint: a clear error, and the last
// good checkpoint stays whole (in the folder moved aside) and resumes.
TEST(KillSafe, VanishedOrReplacedCheckpointFolderGivesClearError) {
  const Fixture& f = fixture();
  for (const std::string how : {"replaced", "deleted"}) {
    const std::string out = f.root + "/" + how, ckpt = out + "/ckpt";
    fs::create_directories(out);
    const Child r = start(train_args(f, out + "/x.avatar", ckpt), out + "/run.log");
    const double t0 = now();
    int st = 0;
    while (!fs::exists(ckpt + "/coarse.ckpt") && ::waitpid(r.pid, &st, WNOHANG) == 0 && now() - t0 < 120)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_TRUE(fs::exists(ckpt + "/coarse.ckpt")) << how << ": no first checkpoint\n" << slurp(r.log);
    ::kill(r.pid, SIGSTOP);  // the swap happens between two checkpoint writes (or during one)
    if (how == "replaced") {
      fs::rename(ckpt, out + "/moved");
      std::ofstream(ckpt) << "not a folder";
    } else {
      fs::remove_all(ckpt);
    }
    ::kill(r.pid, SIGCONT);
    st = finish(r);
    const std::string log = slurp(r.log);
    EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) != 0) << how << ": status " << st << "\n" << log;
    EXPECT_NE(log.find("cannot write a checkpoint of the coarse stage"), std::string::npos) << how << "\n" << log;
    EXPECT_NE(log.find("checkpoint folder " + ckpt), std::string::npos) << how << "\n" << log;
    EXPECT_NE(log.find("last good checkpoint"), std::string::npos) << how << "\n" << log;
    EXPECT_FALSE(fs::exists(out + "/x.avatar")) << how;
    if (how == "replaced") {
      const auto info = model::inspect_checkpoint(out + "/moved/coarse.ckpt");
      EXPECT_GE(info.epochs_done, 1);
      // Put back, the folder resumes from it (after its stale temp file, if any, is cleaned).
      fs::remove(ckpt);
      fs::rename(out + "/moved", ckpt);
      const Child again = start(train_args(f, out + "/x.avatar", ckpt), out + "/again.log");
      ASSERT_TRUE(succeeded(finish(again))) << slurp(again.log);
      const model::Avatar a = model::Avatar::load(out + "/x.avatar");
      ASSERT_FALSE(a.meta["history"]["resumed"].empty());
      EXPECT_EQ(a.meta["history"]["resumed"][0]["epoch"], info.epochs_done);
      for (const auto& e : fs::directory_iterator(ckpt))
        EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
    }
  }
}
