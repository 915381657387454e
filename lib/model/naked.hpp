// naked.hpp: the posed naked body as a prediction: the yardstick a clothed avatar (trained or fitted)
// has to beat on held-out poses (`skirt eval --naked`, skirt_body_evaluate).
#pragma once

#include <vector>

#include "model/avatar.hpp"

namespace skirt::model {

// The paper's metrics of the body's posed vertices (with the poser's vertex normals) against each
// frame's scan, frame-averaged like Animator::evaluate. Throws kInvalidArgument for a pose of another
// body, kInvalidSize for no frames.
EvalResult evaluate_naked_body(Runtime& rt, const body::BodyModel& body, const std::vector<CaptureFrame>& frames,
                               const std::vector<float>& betas);

}  // namespace skirt::model
