// test_io_config.cpp: PNG writing/reading through libpng and the JSON config helpers (line/column parse
// errors, strict override merging).
#include <gtest/gtest.h>

#include <initializer_list>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/json_config.hpp"
#include "io/png.hpp"
#include "test_support.hpp"

namespace skirt::io {
namespace {

using test::expect_error;

std::vector<unsigned char> gradient(int w, int h, int c) {
  std::vector<unsigned char> px(static_cast<size_t>(w) * h * c);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k)
        px[(static_cast<size_t>(y) * w + x) * c + k] = static_cast<unsigned char>(x * 7 + y * 13 + k * 50);
  return px;
}

TEST(Png, RoundTripRgbAndRgba) {
  for (int c : {3, 4}) {
    const std::string path = test::temp_dir() + "/img.png";
    const std::vector<unsigned char> px = gradient(37, 21, c);
    write_png(path, 37, 21, c, px);
    const std::vector<unsigned char> raw = read_file(path);
    ASSERT_GT(raw.size(), 8u);
    EXPECT_EQ(raw[1], 'P');  // \x89PNG signature
    const PngImage img = read_png(path);
    EXPECT_EQ(img.width, 37);
    EXPECT_EQ(img.height, 21);
    EXPECT_EQ(img.channels, c);
    EXPECT_EQ(img.pixels, px);
  }
}

TEST(Png, BadArgumentsAndFiles) {
  const std::string dir = test::temp_dir();
  expect_error([&] { write_png(dir + "/a.png", 4, 4, 2, std::vector<unsigned char>(32)); }, ErrorCode::kInvalidArgument,
               {"3 or 4 channels"});
  expect_error([&] { write_png(dir + "/a.png", 0, 4, 3, {}); }, ErrorCode::kInvalidArgument, {"width"});
  expect_error([&] { write_png(dir + "/a.png", 4, 4, 3, std::vector<unsigned char>(47)); }, ErrorCode::kInvalidSize,
               {"47 bytes", "needs 48"});
  expect_error([&] { write_png("/nonexistent/skirt/a.png", 2, 2, 3, std::vector<unsigned char>(12)); }, ErrorCode::kIo,
               {"/nonexistent/skirt/a.png"});
  write_file_atomic(dir + "/text.png", std::string("not an image at all"));
  expect_error([&] { read_png(dir + "/text.png"); }, ErrorCode::kFormat, {"text.png", "not a PNG file"});
  write_png(dir + "/ok.png", 16, 16, 3, gradient(16, 16, 3));
  std::vector<unsigned char> raw = read_file(dir + "/ok.png");
  raw.resize(raw.size() / 2);
  write_file_atomic(dir + "/cut.png", raw.data(), raw.size());
  expect_error([&] { read_png(dir + "/cut.png"); }, ErrorCode::kFormat, {"cut.png"});
}

TEST(Json, LoadWithCommentsAndSyntaxErrors) {
  const std::string dir = test::temp_dir();
  write_file_atomic(dir + "/ok.json", std::string("// defaults\n{\n  \"lr\": 3e-4, /* Adam */\n  \"steps\": 10\n}\n"));
  const json j = load_json(dir + "/ok.json");
  EXPECT_DOUBLE_EQ(j["lr"].get<double>(), 3e-4);
  EXPECT_EQ(j["steps"].get<int>(), 10);
  write_file_atomic(dir + "/bad.json", std::string("{\n  \"a\": 1,\n  \"b\": ]\n}\n"));
  expect_error([&] { load_json(dir + "/bad.json"); }, ErrorCode::kFormat, {"bad.json line 3, column 8:"});
  write_file_atomic(dir + "/cut.json", std::string("{\"a\": [1, 2"));
  expect_error([&] { load_json(dir + "/cut.json"); }, ErrorCode::kFormat, {"cut.json line 1"});
  expect_error([] { load_json("/nonexistent/skirt/c.json"); }, ErrorCode::kIo, {"/nonexistent/skirt/c.json"});
}

// Nesting is bounded at parse time: printing or copying a 10^5-deep value overflowed the stack (fuzzing).
TEST(Json, NestingDepthIsBounded) {
  auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_TRUE(parse_json(nested(kMaxJsonDepth), "ok.json").is_array());
  expect_error([&] { parse_json("{\"a\": " + nested(kMaxJsonDepth) + "}", "deep.json"); }, ErrorCode::kFormat,
               {"deep.json", "nested deeper than 256"});
  expect_error([&] { parse_json(nested(200000), "overrides", ErrorCode::kInvalidArgument); },
               ErrorCode::kInvalidArgument, {"overrides", "nested deeper"});
}

TEST(Json, MergeOverridesStrictly) {
  const json defaults = json::parse(R"({"name": "skirt", "optim": {"lr": 0.001, "steps": 100, "betas": [0.9, 0.999]},
                                        "seed": null, "verbose": false})");
  json cfg = defaults;
  merge_overrides(cfg, json::parse(R"({"optim": {"lr": 5e-4, "betas": [0.5]}, "seed": 7, "verbose": true})"), "cli");
  EXPECT_DOUBLE_EQ(cfg["optim"]["lr"].get<double>(), 5e-4);
  EXPECT_EQ(cfg["optim"]["steps"].get<int>(), 100);        // untouched sibling kept
  EXPECT_EQ(cfg["optim"]["betas"], json::parse("[0.5]"));  // arrays replaced whole
  EXPECT_EQ(cfg["seed"].get<int>(), 7);
  EXPECT_TRUE(cfg["verbose"].get<bool>());
  merge_overrides(cfg, json::parse(R"({"optim": {"steps": 2.5}})"), "cli");  // any number for a number
  EXPECT_DOUBLE_EQ(cfg["optim"]["steps"].get<double>(), 2.5);

  json keep = defaults;
  expect_error([&] { merge_overrides(keep, json::parse(R"({"optim": {"lr": 1, "lrr": 2}})"), "train.json"); },
               ErrorCode::kInvalidArgument,
               {"train.json: unknown key 'optim.lrr'", "valid in 'optim': betas, lr, steps"});
  EXPECT_EQ(keep, defaults);  // a rejected merge changes nothing
  expect_error([&] { merge_overrides(keep, json::parse(R"({"nme": "x"})"), "cli"); }, ErrorCode::kInvalidArgument,
               {"unknown key 'nme'", "(valid: name, optim, seed, verbose)"});
  expect_error([&] { merge_overrides(keep, json::parse(R"({"optim": 3})"), "cli"); }, ErrorCode::kInvalidArgument,
               {"key 'optim' must be an object, got a number"});
  expect_error([&] { merge_overrides(keep, json::parse(R"({"verbose": "yes"})"), "cli"); }, ErrorCode::kInvalidArgument,
               {"key 'verbose' must be a boolean, got a string"});
  expect_error([&] { merge_overrides(keep, json::parse("[1]"), "cli"); }, ErrorCode::kInvalidArgument,
               {"overrides must be a JSON object"});
}

}  // namespace
}  // namespace skirt::io
