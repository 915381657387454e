// test_model_job_estimate.cpp: the training job's one time estimate (model/job_estimate.hpp) on
// synthetic timelines: exact when the priors are right, within a factor of 1.5 of the true end from
// 10 % of the job on when they are off by 30 %, unaffected by a slow first step, exact once the last
// phase runs; resumed and skipped phases; and the phases training_phases() derives from configs.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model/config.hpp"
#include "model/job_estimate.hpp"
#include "model/train_cost.hpp"

using skirt::model::JobEstimate;

namespace {

struct PhaseTruth {
  double units, seconds_per_unit, prior;
};

// Runs a timeline (first unit of each phase `first_extra` seconds slower) and returns, per update,
// (time, predicted end = time + remaining); the true end is the last time.
std::vector<std::pair<double, double>> simulate(const std::vector<PhaseTruth>& truth, double first_extra, double* end) {
  std::vector<JobEstimate::Phase> phases;
  for (size_t i = 0; i < truth.size(); ++i) phases.push_back({"p" + std::to_string(i), truth[i].units, truth[i].prior});
  double t = 2.0;  // setup before the first phase
  JobEstimate e(phases, 0.0);
  std::vector<std::pair<double, double>> out;
  for (size_t i = 0; i < truth.size(); ++i) {
    e.begin(static_cast<int>(i), t);
    for (int u = 1; u <= truth[i].units; ++u) {
      t += truth[i].seconds_per_unit + (u == 1 ? first_extra : 0);
      e.update(u, t);
      EXPECT_GE(e.remaining(), 0);
      EXPECT_NEAR(e.fraction(), t / (t + e.remaining()), 1e-12);
      out.push_back({t, t + e.remaining()});
    }
  }
  *end = t;
  return out;
}

// A quick-preset-like job: cheap coarse steps, a field phase, expensive fine steps.
std::vector<PhaseTruth> job(double prior_error) {
  return {{80, 0.2, 0.2}, {1, 6.0, 6.0 * prior_error}, {120, 1.0, 1.0 * prior_error}};
}

TEST(JobEstimate, ExactWithRightPriors) {
  double end = 0;
  const auto tl = simulate(job(1.0), 0.0, &end);
  for (const auto& [t, pred] : tl) EXPECT_NEAR(pred, end, 1e-6 * end) << "at t = " << t;
}

TEST(JobEstimate, WithinFactorOneAndAHalfAfterTenPercent) {
  for (double err : {0.7, 1.3}) {
    double end = 0;
    const auto tl = simulate(job(err), 1.5, &end);  // priors 30 % off, a slow first step per phase
    double worst = 1;
    for (const auto& [t, pred] : tl) {
      if (t < 0.1 * end) continue;
      const double ratio = pred > end ? pred / end : end / pred;
      worst = std::max(worst, ratio);
    }
    EXPECT_LT(worst, 1.5) << "prior error " << err;
    // Once the last phase has run a few steps, only its measured rate matters: close to exact.
    EXPECT_NEAR(tl[tl.size() - 100].second, end, 0.02 * end);
    EXPECT_DOUBLE_EQ(tl.back().second, end);
  }
}

TEST(JobEstimate, FirstUnitLeftOutOfTheRate) {
  JobEstimate e({{"a", 10, 1}}, 0.0);
  e.begin(0, 0.0);
  e.update(1, 5.0);                          // a 5 s first step (kernel builds), then 1 s steps
  EXPECT_DOUBLE_EQ(e.remaining(), 9 * 5.0);  // one unit measured: all we know
  e.update(2, 6.0);
  e.update(3, 7.0);
  EXPECT_DOUBLE_EQ(e.remaining(), 7 * 1.0);
  EXPECT_DOUBLE_EQ(e.elapsed(), 7.0);
  EXPECT_DOUBLE_EQ(e.fraction(), 0.5);
}

TEST(JobEstimate, NothingMeasuredYetAndResumedRuns) {
  JobEstimate e({{"coarse", 10, 1}, {"fine", 10, 4}}, 0.0);
  EXPECT_LT(e.remaining(), 0);
  EXPECT_EQ(e.fraction(), 0.0);
  // A resumed run: coarse finished before; fine starts with 6 of 10 steps done.
  e.begin(1, 3.0, 6);
  EXPECT_LT(e.remaining(), 0);  // no rate known in this run yet
  e.update(7, 5.0);
  EXPECT_DOUBLE_EQ(e.remaining(), 3 * 2.0);
  EXPECT_EQ(e.phase(), 1);
  // A phase with prior cost 0 after a measured one: no time for it, nothing breaks.
  JobEstimate z({{"a", 4, 1}, {"b", 1, 0}}, 0.0);
  z.begin(0, 0.0);
  z.update(1, 1.0);
  EXPECT_DOUBLE_EQ(z.remaining(), 3.0);
}

TEST(JobEstimate, LaterPhasesPricedByMeasuredSecondsPerCost) {
  JobEstimate e({{"coarse", 10, 1}, {"field", 1, 20}, {"fine", 10, 3}}, 0.0);
  e.begin(0, 0.0);
  for (int u = 1; u <= 4; ++u) e.update(u, 2.0 * u);  // 2 s per unit of prior cost 1
  EXPECT_DOUBLE_EQ(e.remaining(), 6 * 2.0 + 20 * 2.0 + 10 * 3 * 2.0);
  e.begin(1, 20.0);  // coarse done at 20 s
  EXPECT_DOUBLE_EQ(e.remaining(), 20 * 2.0 + 10 * 3 * 2.0);
  e.update(1, 80.0);  // the field took 60 s, 3x its prior: later phases get dearer
  e.begin(2, 80.0);
  const double spc = (20.0 + 60.0) / (10 * 1 + 20);
  EXPECT_NEAR(e.remaining(), 10 * 3 * spc, 1e-9);
}

TEST(TrainingPhases, FollowTheMethod) {
  using namespace skirt::model;
  const ModelConfig skirt_cfg = make_config("quick", "skirt");
  const auto p = training_phases(skirt_cfg, 16, 3000, 3000, 24);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0].name, "coarse");
  EXPECT_EQ(p[1].name, "field");
  EXPECT_EQ(p[2].name, "fine");
  EXPECT_EQ(p[0].units, 4.0 * skirt_cfg.coarse.epochs);  // 16 frames / batch 4
  EXPECT_EQ(p[1].units, 1.0);
  EXPECT_EQ(p[2].units, 4.0 * skirt_cfg.fine.epochs);
  for (const auto& ph : p) EXPECT_GT(ph.unit_cost, 0) << ph.name;
  EXPECT_GT(p[2].unit_cost, p[0].unit_cost);  // the UNet and LBS network make fine steps dearer
  const auto pop = training_phases(make_config("quick", "pop"), 17, 3000, 3000, 24);
  ASSERT_EQ(pop.size(), 1u);
  EXPECT_EQ(pop[0].name, "fine");
  EXPECT_EQ(pop[0].units, 5.0 * make_config("quick", "pop").fine.epochs);  // 17 frames: 5 batches
}

}  // namespace
