// test_determinism.cpp: golden values of the RNG-driven host paths (the portable RNG's stream, its
// uniform and normal samples and shuffle; the initial parameters of the three networks; the procedural
// body; a synthetic motion and scan; upsampling's chosen faces), computed once and written here. They
// pass only where the compiler and standard library give these paths identical bits, so a fixed-seed
// run starts from the same weights, data and epoch order with gcc and clang (issue 17).
// Host-only: no OpenCL device.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <numeric>
#include <vector>

#include "base/rng.hpp"
#include "body/procedural_body.hpp"
#include "model/upsample.hpp"
#include "nn/lbs_net.hpp"
#include "nn/params.hpp"
#include "nn/shape_decoder.hpp"
#include "nn/unet.hpp"
#include "synth/motion.hpp"
#include "synth/scan.hpp"

namespace {

using namespace skirt;

// FNV-1a over the bytes of the values (floats by their bits).
template <class T>
uint64_t fnv(const std::vector<T>& v) {
  uint64_t h = 1469598103934665603ULL;
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (size_t i = 0; i < v.size() * sizeof(T); ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

const body::BodyModel& test_body() {
  static const body::BodyModel b = body::make_procedural_body();
  return b;
}

TEST(Determinism, RngStream) {
  Rng a(0), b(20261220);
  std::vector<uint32_t> first = {a.next(), a.next(), a.next(), a.next()};
  EXPECT_EQ(first, (std::vector<uint32_t>{1774745655u, 1721023772u, 2742778566u, 1462576236u}));
  std::vector<uint32_t> s(10000);
  for (auto& x : s) x = b.next();
  EXPECT_EQ(fnv(s), 1481372588520236451ULL);
  Rng c(7);
  EXPECT_EQ(c.below(100), 4u);
}

TEST(Determinism, UniformAndNormalSamples) {
  Rng g(42);
  std::vector<float> u(1000), n(1000);
  for (auto& x : u) x = g.uniform();
  for (auto& x : n) x = g.normal();
  EXPECT_EQ(bits(u[0]), 1061909383u);
  EXPECT_EQ(bits(n[0]), 1057962340u);
  EXPECT_EQ(fnv(u), 9271626057843527083ULL);
  EXPECT_EQ(fnv(n), 10974171460928838863ULL);
}

TEST(Determinism, Shuffle) {
  std::vector<int> v(100);
  std::iota(v.begin(), v.end(), 0);
  Rng(7).shuffle(v);
  EXPECT_EQ(std::vector<int>(v.begin(), v.begin() + 10), (std::vector<int>{99, 74, 61, 67, 8, 41, 78, 71, 85, 5}));
  EXPECT_EQ(fnv(v), 17203852282861132275ULL);
}

TEST(Determinism, InitialParameters) {
  nn::ParameterStore store(3);
  nn::ShapeDecoderConfig dc;
  dc.in_channels = 13;
  dc.width = 32;
  nn::ShapeDecoder dec(store, dc, "dec");
  nn::UNetConfig uc;
  uc.nf = 4;
  uc.out_channels = 8;
  nn::UNet unet(store, uc, "unet");
  nn::LbsNetConfig lc;
  lc.width = 32;
  lc.code_channels = 8;
  nn::LbsNet lbs(store, lc, "lbs");
  const std::vector<float> p(store.host(0), store.host(0) + store.n_params());
  EXPECT_EQ(p.size(), 178150u);
  EXPECT_EQ(fnv(p), 1587228134583640541ULL);
}

TEST(Determinism, ProceduralBody) {
  EXPECT_EQ(test_body().num_vertices, 7152);
  EXPECT_EQ(fnv(test_body().vertices), 11344882670917323984ULL);
  EXPECT_EQ(fnv(test_body().weights), 3398021233647000728ULL);
}

TEST(Determinism, SyntheticMotionAndScan) {
  const auto prog = synth::default_program(synth::Split::kTest, 30, 30.f, 5);
  const auto m = synth::procedural_motion(test_body(), prog, 30.f);
  EXPECT_EQ(fnv(m.poses), 544968848399782271ULL);
  synth::ScanOptions so;
  so.points = 2000;
  const synth::ScanCloud c = synth::sample_scan({&test_body().vertices, &test_body().faces}, {}, {}, so, 11);
  ASSERT_EQ(c.points.size(), 6000u);
  EXPECT_EQ(bits(c.points[0]), 1027475319u);
  EXPECT_EQ(fnv(c.points), 545432173360608985ULL);
  EXPECT_EQ(fnv(c.normals), 8726126305883830732ULL);
}

TEST(Determinism, UpsamplingFaces) {
  const auto& b = test_body();
  std::vector<int> point_face;
  std::vector<float> weight;
  for (int f = 0; f < b.num_faces(); f += 3) point_face.push_back(f), weight.push_back(float(f % 17));
  const auto s = model::sample_weighted_faces(b, point_face, weight, 500, 9);
  ASSERT_EQ(s.face.size(), 500u);
  EXPECT_EQ(std::vector<int>(s.face.begin(), s.face.begin() + 5), (std::vector<int>{1200, 2286, 6165, 13749, 11583}));
  EXPECT_EQ(fnv(s.face), 16948771022930296269ULL);
  EXPECT_EQ(fnv(s.bary), 13942379516100560333ULL);
}

}  // namespace
