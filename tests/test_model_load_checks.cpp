// test_model_load_checks.cpp: what loading trusts (issue 16, item 6): avatar files with absurd config
// sizes, NaN parameters or wrongly typed body sections; JSON numbers out of range (1e999, 1e300 for an
// integer key); paths stored in avatars that name a FIFO or a device; and the clean-up of the temp files
// a checkpoint write killed midway leaves in the checkpoint folder.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "base/container.hpp"
#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "body/procedural_body.hpp"
#include "body/smpl_loader.hpp"
#include "bounded_child.hpp"
#include "io/json_config.hpp"
#include "model/avatar.hpp"
#include "model/config.hpp"
#include "model/trainer.hpp"
#include "test_support.hpp"

namespace skirt::model {
namespace {

using test::expect_error;
namespace fs = std::filesystem;

constexpr char kAvatarMagic[8] = {'S', 'K', 'I', 'R', 'T', 'A', 'V', 'T'};

// An avatar file with the given JSON sections (config, body) and tiny arrays.
std::string write_avatar(const std::string& name, const std::string& config, const std::string& body,
                         std::vector<float> params = {1, 2, 3}) {
  BinWriter w;
  w.add("config", config);
  w.add("body", body);
  w.add("params", params);
  w.add("state", std::vector<float>{});
  w.add("coarse_points", std::vector<float>{});
  w.add("w_field", std::vector<float>{});
  w.add("query_face", std::vector<int>{0, 1});
  w.add("query_bary", std::vector<float>{1, 0, 0, 0, 1, 0});
  w.add("meta", std::string("{}"));
  const std::string path = test::temp_dir() + "/" + name;
  w.save(path, kAvatarMagic, kAvatarVersion);
  return path;
}

std::string quick_config_with(const char* section, const char* key, const nlohmann::json& value) {
  nlohmann::json c = to_json(make_config("quick"));
  if (*section)
    c[section][key] = value;
  else
    c[key] = value;
  return c.dump();
}

const std::string kBody = R"({"kind": "procedural"})";

TEST(AvatarLoad, AcceptsAWellFormedFile) {
  EXPECT_NO_THROW(Avatar::load(write_avatar("ok.skirt", to_json(make_config("quick")).dump(), kBody)));
}

// Once accepted, then asked for terabytes when the networks were allocated.
TEST(AvatarLoad, AbsurdConfigSizesAreRefusedOnLoad) {
  expect_error([] { Avatar::load(write_avatar("w.skirt", quick_config_with("fine", "width", 1 << 20), kBody)); },
               ErrorCode::kFormat, {"w.skirt", "fine.width", "[16, 4096]", "1048576"});
  expect_error([] { Avatar::load(write_avatar("q.skirt", quick_config_with("coarse", "query_res", 100000), kBody)); },
               ErrorCode::kFormat, {"coarse.query_res"});
  expect_error([] { Avatar::load(write_avatar("n.skirt", quick_config_with("", "scan_points", 2000000000), kBody)); },
               ErrorCode::kFormat, {"scan_points"});
  // Each value in range, their product not: 64 frames of 512^2 queries through 4096-wide layers.
  nlohmann::json c = to_json(make_config("quick"));
  c["batch"] = 64;
  c["fine"]["query_res"] = 512;
  c["fine"]["width"] = 4096;
  expect_error([&] { Avatar::load(write_avatar("p.skirt", c.dump(), kBody)); }, ErrorCode::kFormat,
               {"MiB", "batch x query_res^2 x width"});
}

TEST(AvatarLoad, NonFiniteParametersAreRefused) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  expect_error(
      [&] {
        Avatar::load(write_avatar("nan.skirt", to_json(make_config("quick")).dump(), kBody, {1, nan}));
      },
      ErrorCode::kFormat, {"nan.skirt", "'params'", "element 1", "NaN/Inf"});
}

TEST(AvatarLoad, WronglyTypedBodySectionsAreFormatErrors) {
  const std::string cfg = to_json(make_config("quick")).dump();
  expect_error([&] { Avatar::load(write_avatar("b1.skirt", cfg, R"({"kind": "procedural", "height": "tall"})")); },
               ErrorCode::kFormat, {"b1.skirt", "height", "must be a number"});
  expect_error([&] { Avatar::load(write_avatar("b2.skirt", cfg, R"([{"kind": "procedural"}])")); }, ErrorCode::kFormat,
               {"must be an object"});
  expect_error([&] { Avatar::load(write_avatar("b3.skirt", cfg, R"({"kind": "npz", "path": 7})")); },
               ErrorCode::kFormat, {"path", "must be a string"});
  expect_error([&] { Avatar::load(write_avatar("b4.skirt", cfg, R"({"kind": "procedural", "betas": {"a": 1}})")); },
               ErrorCode::kFormat, {"betas"});
  // The config section likewise: a string for a number, an array for an object.
  expect_error([] { Avatar::load(write_avatar("c1.skirt", quick_config_with("", "batch", "four"), kBody)); },
               ErrorCode::kFormat, {"batch", "must be an integer"});
  expect_error(
      [] { Avatar::load(write_avatar("c2.skirt", quick_config_with("", "fine", nlohmann::json::array()), kBody)); },
      ErrorCode::kFormat, {"'fine' must be an object"});
}

// field.blend (metres) is optional in stored configs: avatars and checkpoints written before the key keep
// the old fixed smoother fidelity (blend 0); a value beyond a metre is refused.
TEST(ConfigKeys, FieldBlendIsOptionalInStoredConfigsAndRangeChecked) {
  const ModelConfig c = make_config("quick", "skirt", {{"field", {{"blend", 0.03}}}}, "o.json");
  EXPECT_FLOAT_EQ(c.field.blend, 0.03f);
  nlohmann::json j = to_json(c);
  ASSERT_TRUE(j["field"].contains("blend"));
  j["field"].erase("blend");
  EXPECT_EQ(config_from_json(j, "old.avatar", ErrorCode::kFormat).field.blend, 0.f);
  expect_error(
      [] {
        make_config("quick", "skirt", {{"field", {{"blend", 2.0}}}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"o.json", "field.blend"});
}

// The learning-rate anneal: constant rates unless lr_final < 1; a half cosine from lr_anneal_from's epoch
// to lr_final at the last epoch; absent from older stored configs (constant rates); range-checked.
TEST(ConfigKeys, LearningRateAnnealIsAHalfCosineToLrFinal) {
  ModelConfig c = make_config("quick", "skirt", {{"optim", {{"lr_final", 0.1}, {"lr_anneal_from", 0.5}}}}, "o.json");
  EXPECT_FLOAT_EQ(c.lr_final, 0.1f);
  for (int e = 0; e <= 15; ++e) EXPECT_EQ(c.lr_scale(e, 31), 1.f) << e;  // epochs 0..15.5: before the anneal
  EXPECT_NEAR(c.lr_scale(23, 31), 0.1 + 0.9 * 0.5 * (1 + std::cos(M_PI * 7.5 / 14.5)), 1e-6);
  EXPECT_FLOAT_EQ(c.lr_scale(30, 31), 0.1f);                                               // the last epoch
  for (int e = 16; e < 31; ++e) EXPECT_LT(c.lr_scale(e, 31), c.lr_scale(e - 1, 31)) << e;  // falls monotonically
  EXPECT_FLOAT_EQ(c.lr_scale(0, 1), 1.f);  // one epoch: nothing to anneal
  c.lr_final = 1.f;
  EXPECT_EQ(c.lr_scale(30, 31), 1.f);
  nlohmann::json j = to_json(make_config("quick", "skirt", {{"optim", {{"lr_final", 0.1}}}}, "o.json"));
  ASSERT_TRUE(j["optim"].contains("lr_final") && j["optim"].contains("lr_anneal_from"));
  j["optim"].erase("lr_final");
  EXPECT_EQ(config_from_json(j, "old.avatar", ErrorCode::kFormat).lr_final, 1.f);
  expect_error(
      [] {
        make_config("quick", "skirt", {{"optim", {{"lr_final", 1.5}}}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"o.json", "optim.lr_final"});
}

// The optional integer switches (int_key(..., optional)): absent from an older stored config they keep the
// behaviour files had before the key (the reference's 1 for these two, the all-query gate's 0 for
// loss.reproj_offset_legs); they are range-checked like any integer key.
TEST(ConfigKeys, OptionalIntegerSwitchesDefaultToTheReferenceAndAreRangeChecked) {
  const ModelConfig c =
      make_config("quick", "skirt", {{"field", {{"body_near_legs", 0}}}, {"fine", {{"lbs_code_grad", 0}}}}, "o.json");
  EXPECT_EQ(c.field.body_near_legs, 0);
  EXPECT_EQ(c.fine.lbs_code_grad, 0);
  nlohmann::json j = to_json(c);
  ASSERT_TRUE(j["field"].contains("body_near_legs") && j["fine"].contains("lbs_code_grad"));
  j["field"].erase("body_near_legs");
  j["fine"].erase("lbs_code_grad");
  const ModelConfig old = config_from_json(j, "old.avatar", ErrorCode::kFormat);
  EXPECT_EQ(old.field.body_near_legs, 1);
  EXPECT_EQ(old.fine.lbs_code_grad, 1);
  // loss.reproj_offset_legs: absent before the key, the gate applied to every query (0)
  nlohmann::json g = to_json(make_config("quick", "skirt", {{"loss", {{"reproj_offset_legs", 1}}}}, "o.json"));
  ASSERT_EQ(g["loss"].value("reproj_offset_legs", -1), 1);
  g["loss"].erase("reproj_offset_legs");
  EXPECT_EQ(config_from_json(g, "old.avatar", ErrorCode::kFormat).loss.reproj_offset_legs, 0);
  expect_error(
      [] {
        make_config("quick", "skirt", {{"loss", {{"reproj_offset_legs", 2}}}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"o.json", "loss.reproj_offset_legs"});
  expect_error(
      [] {
        make_config("quick", "skirt", {{"fine", {{"lbs_code_grad", 2}}}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"o.json", "fine.lbs_code_grad"});
  expect_error(
      [] {
        make_config("quick", "skirt", {{"field", {{"body_near_legs", 0.5}}}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"field.body_near_legs", "must be an integer"});
}

TEST(JsonNumbers, OutOfRangeNumbersAreFormatOrArgumentErrors) {
  // nlohmann throws out_of_range for 1e999, which escaped as SKIRT_ERROR_INTERNAL.
  expect_error([] { io::parse_json(R"({"a": {"b": [1, 1e999]}})", "t.json"); }, ErrorCode::kFormat,
               {"t.json", "1e999", "out of range"});
  expect_error([] { io::parse_json("-1e999", "t.json", ErrorCode::kInvalidArgument); }, ErrorCode::kInvalidArgument,
               {"out of range"});
  // 1e300 for an integer key once went through an undefined float-to-int conversion.
  expect_error(
      [] {
        make_config("quick", "skirt", {{"fine", {{"epochs", 1e300}}}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"o.json", "fine.epochs", "must be an integer", "1e+300"});
  expect_error(
      [] {
        make_config("quick", "skirt", {{"batch", 2.5}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"batch", "must be an integer"});
  expect_error(
      [] {
        make_config("quick", "skirt", {{"optim", {{"lr_network", 1e30}}}}, "o.json");
      },
      ErrorCode::kInvalidArgument, {"optim.lr_network"});
  EXPECT_EQ(make_config("quick", "skirt", {{"batch", 2.0}}, "o.json").batch, 2);  // integral floats are fine
  // The checked readers themselves: unsigned values past INT64_MAX, negative zero range ends.
  expect_error([] { io::json_int(nlohmann::json(uint64_t(1) << 63), 0, 10, "x"); }, ErrorCode::kFormat, {"x must be"});
  EXPECT_EQ(io::json_int(nlohmann::json(-3), -5, -1, "x"), -3);
  expect_error([] { io::json_int(nlohmann::json(3u), -5, -1, "x"); }, ErrorCode::kFormat, {"[-5, -1]"});
  expect_error([] { io::json_number(nlohmann::json("1"), 0, 1, "y"); }, ErrorCode::kFormat, {"y must be a number"});
}

// A path stored in an avatar body spec is a user path like any other: regular files of bounded size only.
TEST(StoredPaths, BodySpecPathToAFifoOrDeviceIsRefusedWithoutBlocking) {
  const std::string fifo = test::temp_dir() + "/body.npz";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string r1 = test::run_bounded(
      [&] {
        try {
          body_from_spec({{"kind", "npz"}, {"path", fifo}});
        } catch (const Error& e) {
          return e.code() == ErrorCode::kIo && std::string(e.what()).find("FIFO") != std::string::npos;
        }
        return false;
      },
      10, uint64_t(2) << 30);
  EXPECT_EQ(r1, "ok");
  // /dev/zero as a body model once grew memory without end (read through an istreambuf_iterator).
  const std::string r2 = test::run_bounded(
      [] {
        try {
          body::load_smpl_npz("/dev/zero");
        } catch (const Error& e) {
          return e.code() == ErrorCode::kIo && std::string(e.what()).find("a device") != std::string::npos;
        }
        return false;
      },
      10, uint64_t(2) << 30);
  EXPECT_EQ(r2, "ok");
  expect_error(
      [] {
        body_from_spec({{"kind", "npz"}, {"path", test::temp_dir()}});
      },
      ErrorCode::kIo, {"is a directory"});
}

TEST(CheckpointFolder, StaleTempFilesOfKilledWritersAreRemovedOnOpen) {
  const std::string dir = test::temp_dir() + "/ckpt";
  ASSERT_TRUE(make_dirs(dir));
  // pid 0x7ffffff0 is above Linux's pid_max (at most 2^22), so its writer is certainly gone.
  const std::string stale = dir + "/fine.ckpt.tmp.2147483632.0";
  const std::string live = dir + "/coarse.ckpt.tmp." + std::to_string(::getpid()) + ".3";
  const std::string other = dir + "/notes.tmp.2147483632.0";
  for (const auto& p : {stale, live, other}) write_file_atomic(p, "partial");
  TrainOptions o;
  o.checkpoint_dir = dir;
  o.stop_after_epochs = 0;  // open (and resume from) the folder, train nothing
  Capture cap;
  cap.body = body::make_procedural_body();
  CaptureFrame f;
  f.name = "f0";
  f.pose.assign(3 * cap.body.num_joints, 0.f);
  f.trans = {0, 0, 0};
  for (int i = 0; i < 200; ++i)
    for (int k = 0; k < 3; ++k) {
      f.scan_points.push_back(0.3f * std::sin(0.1f * (i + 1) * (k + 1)));
      f.scan_normals.push_back(k == 1 ? 1.f : 0.f);
    }
  cap.frames = {f, f};
  const ModelConfig cfg = make_config("quick", "pop",
                                      {{"batch", 1},
                                       {"scan_points", 100},
                                       {"fine",
                                        {{"query_res", 16},
                                         {"epochs", 1},
                                         {"width", 16},
                                         {"unet_nf", 1},
                                         {"pose_feat", 1},
                                         {"geom_feat", 1},
                                         {"geom_map_res", 4},
                                         {"lbs_width", 16},
                                         {"lbs_warmup_steps", 0}}},
                                       {"field", {{"res_xy", 8}, {"res_z", 4}}}},
                                      "test");
  const TrainResult r = train(test::runtime(), cfg, cap, {{"kind", "procedural"}}, o);
  EXPECT_FALSE(r.finished);
  EXPECT_FALSE(fs::exists(stale)) << "a dead writer's checkpoint temp file is left behind";
  EXPECT_TRUE(fs::exists(live)) << "a running writer's temp file must be kept";
  EXPECT_TRUE(fs::exists(other)) << "only checkpoint temp files are touched";
  EXPECT_EQ(remove_stale_temp_files(dir, ".ckpt"), 0);
}

}  // namespace
}  // namespace skirt::model
