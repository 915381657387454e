// train_cost.hpp: the phases of a training job (coarse steps, the LBS field and warm-up, fine steps)
// with a prior cost per unit, from the config and the query counts alone, for JobEstimate: the
// estimate of the whole job before a phase has run prices it by these costs, scaled by the seconds
// per cost measured on the phases already run. The coefficients were fitted to step times measured
// on PoCL's CPU device (README, "Training progress"); only their ratios matter.
#pragma once

#include <vector>

#include "model/config.hpp"
#include "model/job_estimate.hpp"

namespace skirt::model {

// frames: training frames; Qc, Qf: the coarse and fine query counts; J: joints.
std::vector<JobEstimate::Phase> training_phases(const ModelConfig& cfg, int frames, int Qc, int Qf, int J);

}  // namespace skirt::model
