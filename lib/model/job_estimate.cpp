// job_estimate.cpp: the phase-wise remaining-time estimate (job_estimate.hpp).
#include "model/job_estimate.hpp"

#include <algorithm>

namespace skirt::model {

JobEstimate::JobEstimate(std::vector<Phase> phases, double start_time)
    : phases_(std::move(phases)), timing_(phases_.size()), start_(start_time), last_t_(start_time) {}

void JobEstimate::begin(int phase, double t, double done) {
  if (phase < 0 || phase >= static_cast<int>(phases_.size())) return;
  for (int i = cur_ + 1; i < phase; ++i) timing_[i].done = phases_[i].units;  // skipped: done, no time
  if (cur_ >= 0 && cur_ < phase) timing_[cur_].t = t, timing_[cur_].done = phases_[cur_].units;
  cur_ = phase;
  Timing& s = timing_[phase];
  s = Timing();
  s.begin_t = s.t = t;
  s.begin_done = s.done = done;
  s.started = true;
  last_t_ = std::max(last_t_, t);
}

void JobEstimate::update(double done, double t) {
  if (cur_ < 0) return;
  Timing& s = timing_[cur_];
  if (s.first_t < 0 && done > s.begin_done) s.first_t = t, s.first_done = done;
  s.done = done;
  s.t = t;
  last_t_ = std::max(last_t_, t);
}

double JobEstimate::unit_seconds(int i, bool allow_raw) const {
  const Timing& s = timing_[i];
  if (!s.started || s.first_t < 0) return -1;
  // Two units past the first: time them alone (the first carries one-off costs).
  if (s.done - s.first_done >= 2) return (s.t - s.first_t) / (s.done - s.first_done);
  const bool closed = s.done >= phases_[i].units;
  if ((closed || allow_raw) && s.done > s.begin_done) return (s.t - s.begin_t) / (s.done - s.begin_done);
  return -1;
}

double JobEstimate::seconds_per_cost() const {
  // Rates without first units where there are any; else whatever has been measured (the job's start).
  for (bool allow_raw : {false, true}) {
    double seconds = 0, cost = 0;
    for (size_t i = 0; i < phases_.size(); ++i) {
      const Timing& s = timing_[i];
      if (!s.started || phases_[i].unit_cost <= 0) continue;
      const double u = unit_seconds(static_cast<int>(i), allow_raw);
      if (u < 0) continue;
      const double n = s.done - s.begin_done;
      seconds += u * n;
      cost += phases_[i].unit_cost * n;
    }
    if (cost > 0) return seconds / cost;
  }
  return -1;
}

double JobEstimate::remaining() const {
  if (cur_ < 0) return -1;
  const double spc = seconds_per_cost();
  double left = 0;
  for (size_t i = cur_; i < phases_.size(); ++i) {
    const bool running = static_cast<int>(i) == cur_;
    const double todo = std::max(0.0, phases_[i].units - (running ? timing_[i].done : 0));
    if (todo == 0) continue;
    // The running phase by its own rate once it has one free of its first unit; else by the prior.
    double u = running ? unit_seconds(cur_, false) : -1;
    if (u < 0 && spc >= 0) u = phases_[i].unit_cost * spc;
    if (u < 0 && running) u = unit_seconds(cur_, true);
    if (u < 0) return -1;
    left += todo * u;
  }
  return left;
}

double JobEstimate::fraction() const {
  const double left = remaining();
  if (left < 0) return 0;
  const double e = elapsed();
  return e + left > 0 ? e / (e + left) : 1;
}

}  // namespace skirt::model
