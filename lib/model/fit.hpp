// fit.hpp: a new outfit from a single posed scan (POP's "unseen outfit" fitting, on SkiRT): the
// avatar's networks stay frozen (BN in inference mode, network learning rate 0) and only a new code
// is optimised with the training losses against that one scan and its body pose: first z_coarse
// through the coarse network (giving the outfit's canonical coarse points and field weights), then
// z_fine through the fine network. Codes start as the reference's N(0, 0.01). The result is added
// to the avatar as a new (unselected) outfit.
#pragma once

#include <functional>
#include <string>

#include "body/body_model.hpp"
#include "model/avatar.hpp"
#include "model/capture.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::model {

struct FitProgress {
  std::string stage;  // "coarse" or "fine"
  int step = 0, steps = 0;
  double loss = 0;  // weighted total of the last step
};

struct FitOptions {
  std::string name;  // the new outfit's name (check_outfit_name; must not be the avatar's already)
  // Adam steps per stage (0 skips the stage's optimisation: the code stays at its initial value).
  int coarse_steps = 150, fine_steps = 300;
  float lr = 5e-3f;  // the codes' learning rate
  uint32_t seed = 1;
  // Called after every step; false cancels (Error(kCancelled); the avatar is left as it was).
  std::function<bool(const FitProgress&)> progress;
};

struct FitResult {
  double coarse_first = 0, coarse_last = 0, fine_first = 0, fine_last = 0;  // losses of the first and last step
};

// Checks the options (kInvalidArgument: bad or taken name, steps outside [0, 100000], lr not in
// (0, 1]), the frame (validate_capture: sizes, NaN) and the body (the avatar's query set), fits and
// appends the outfit. An avatar from before multi-outfit training gets an outfit list first.
FitResult fit_outfit(Runtime& rt, Avatar& avatar, const body::BodyModel& body, const CaptureFrame& frame,
                     const FitOptions& options);

// Gives an avatar without an outfit list (a file from before multi-outfit training) one, holding its
// single outfit (the code layout from its networks; J: the body's joints). No-op otherwise.
void ensure_outfit_list(Avatar& avatar, int joints);

}  // namespace skirt::model
