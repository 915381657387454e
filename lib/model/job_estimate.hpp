// job_estimate.hpp: one estimate of the time left in a job made of sequential phases (training:
// coarse steps, then the field and LBS warm-up, then fine steps). The running phase is timed per unit
// of work (its first unit, which pays for kernel builds and first-touch allocations, left out once
// others exist); phases not yet run are priced by their prior cost (any unit) times the seconds per
// prior-cost unit measured so far. Pure host arithmetic on caller-given times, so it is unit-tested
// on synthetic timelines.
#pragma once

#include <string>
#include <vector>

namespace skirt::model {

class JobEstimate {
 public:
  struct Phase {
    std::string name;
    double units = 0;      // work units (steps) in the phase
    double unit_cost = 0;  // prior cost of one unit, in any unit shared by all phases
  };
  JobEstimate(std::vector<Phase> phases, double start_time);

  // Phase `phase` starts at time t with `done` units already finished (a resumed run); phases before
  // it are finished, and skipped ones count as done without time.
  void begin(int phase, double t, double done = 0);
  // `done` units of the running phase are finished at time t.
  void update(double done, double t);

  double elapsed() const { return last_t_ - start_; }
  // Seconds left after the last update; negative when nothing has been measured yet.
  double remaining() const;
  // elapsed / (elapsed + remaining): the share of the job's time done (0 before any measurement).
  double fraction() const;
  int phase() const { return cur_; }

 private:
  struct Timing {
    double begin_t = 0, begin_done = 0;   // when the phase started and the units done then
    double first_t = -1, first_done = 0;  // time and units at its first update (after unit one)
    double done = 0, t = 0;               // the last update
    bool started = false;
  };
  // Measured seconds per unit of a phase (< 0: unknown); allow_raw: also from its first unit alone.
  double unit_seconds(int phase, bool allow_raw) const;
  double seconds_per_cost() const;  // measured seconds per prior-cost unit (< 0: unknown)
  std::vector<Phase> phases_;
  std::vector<Timing> timing_;
  double start_, last_t_;
  int cur_ = -1;
};

}  // namespace skirt::model
