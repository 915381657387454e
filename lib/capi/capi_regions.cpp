// capi_regions.cpp: the metrics by body region through the C API (skirt_avatar_evaluate_regions).
#include <cstddef>
#include <cstring>

#include "capi_internal.hpp"
#include "model/regions.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

extern "C" {

SKIRT_API void skirt_region_metrics_init(skirt_region_metrics* m) {
  if (!zero_init(m)) return;
}

SKIRT_API const char* skirt_region_name(int32_t region) {
  if (region < 0 || region >= SKIRT_REGION_COUNT) return nullptr;
  return skirt::model::region_name(static_cast<skirt::model::Region>(region));
}

SKIRT_API skirt_status skirt_avatar_evaluate_regions(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                                     const skirt_dataset* ds, skirt_split split,
                                                     skirt_region_metrics* out) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need_avatar(a);
    need(ds, "dataset");
    need(out, "out");
    check_struct(out->struct_size, offsetof(skirt_region_metrics, weight_distance), "skirt_region_metrics");
    const bool weights = out->struct_size >= sizeof(skirt_region_metrics);
    const auto& cap = ds->split(checked_split(split));
    if (cap.frames.empty()) skirt::fail(ErrorCode::kInvalidSize, "the dataset split has no frames");
    auto& an = animator_for(ctx, a, body);
    const auto r = skirt::model::region_metrics(*ctx->rt, an, cap);
    out->frames = r.frames;
    out->cd = r.cd;
    out->nml = r.nml;
    for (int k = 0; k < SKIRT_REGION_COUNT; ++k) {
      const auto& row = r.rows[k];
      out->scan_points[k] = row.scan_points, out->pred_points[k] = row.pred_points;
      out->s2m[k] = row.s2m, out->m2s[k] = row.m2s, out->region_nml[k] = row.nml, out->cd_share[k] = row.cd_share;
      if (weights) out->weight_distance[k] = row.weight_distance, out->leg_blend[k] = row.leg_blend;
    }
  });
}

}  // extern "C"
