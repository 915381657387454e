// capi_naked.cpp: skirt_body_evaluate, the posed naked body as a prediction on a dataset split (the
// yardstick a clothed avatar has to beat; model/naked.hpp computes it).
#include "capi_internal.hpp"
#include "model/naked.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

extern "C" {

SKIRT_API skirt_status skirt_body_evaluate(skirt_context* ctx, const skirt_body* body, const skirt_dataset* ds,
                                           skirt_split split, skirt_metrics* out) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need(ds, "dataset");
    need(out, "out");
    check_struct(out->struct_size, sizeof(skirt_metrics), "skirt_metrics");
    const auto& cap = ds->split(checked_split(split));
    if (cap.frames.empty()) skirt::fail(ErrorCode::kInvalidSize, "the dataset split has no frames");
    const auto r = skirt::model::evaluate_naked_body(*ctx->rt, body ? body->model : ds->body, cap.frames, cap.betas);
    fill_metrics(r, static_cast<int32_t>(cap.frames.size()), out);
  });
}

}  // extern "C"
