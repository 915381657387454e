// mesh_uv_pack.cpp: two skyline rules and MaxRects, each over four orderings; the best scale wins.
#include "body/mesh_uv_pack.hpp"

#include <algorithm>

#include "base/error.hpp"

namespace skirt::body {
namespace {

// Skyline packing of the chart boxes in the given order, each tried upright and turned by 90 degrees, at
// the position of lowest top (or least area wasted beneath); returns false if they do not fit.
bool skyline_pack(const std::vector<std::pair<double, double>>& boxes, const std::vector<int>& order, double scale,
                  double margin, bool min_waste, std::vector<PackedBox>& out) {
  // Skyline: segments (x start, height) covering [margin, 1 - margin], sorted by x.
  std::vector<std::pair<double, double>> sky = {{margin, margin}};
  const double right = 1.0 - margin;
  for (int c : order) {
    double best_score = 1e300, best_top = 0, best_x = 0, best_y = 0;
    int best_turn = -1;
    for (int turn = 0; turn < 2; ++turn) {
      const double w = (turn ? boxes[c].second : boxes[c].first) * scale,
                   h = (turn ? boxes[c].first : boxes[c].second) * scale;
      for (size_t i = 0; i < sky.size(); ++i) {
        const double x = sky[i].first;
        if (x + w > right) break;
        // The box claims [x, x + w + margin): its right margin must clear the skyline too.
        const double end = std::min(right, x + w + margin);
        double y = 0, waste = 0;
        for (size_t k = i; k < sky.size() && sky[k].first < end; ++k) y = std::max(y, sky[k].second);
        if (y + h > right) continue;
        // Area left unusable under the box (between it and the skyline).
        for (size_t k = i; k < sky.size() && sky[k].first < end; ++k) {
          const double s1 = std::min(end, k + 1 < sky.size() ? sky[k + 1].first : right);
          waste += (y - sky[k].second) * (s1 - sky[k].first);
        }
        const double score = min_waste ? waste + 1e-3 * (y + h) : y + h;
        if (score < best_score - 1e-12 || (score < best_score + 1e-12 && x < best_x)) {
          best_score = score, best_top = y + h, best_x = x, best_y = y, best_turn = turn;
        }
      }
    }
    if (best_turn < 0) return false;
    out[c] = {best_x, best_y, best_turn == 1};
    // Raise the skyline over [x, x + w + margin) to top + margin.
    const double x0 = best_x,
                 x1 = std::min(right, best_x + (best_turn ? boxes[c].second : boxes[c].first) * scale + margin);
    std::vector<std::pair<double, double>> next;
    for (size_t k = 0; k < sky.size() && sky[k].first < x0; ++k) next.push_back(sky[k]);
    next.emplace_back(x0, best_top + margin);
    for (size_t k = 0; k < sky.size(); ++k) {
      const double s1 = k + 1 < sky.size() ? sky[k + 1].first : right;
      if (s1 > x1) next.emplace_back(std::max(sky[k].first, x1), sky[k].second);
    }
    sky.swap(next);
  }
  return true;
}

// MaxRects packing (best short side fit): free space is kept as maximal empty rectangles; each box, in
// the given order, upright or turned, goes where it leaves the smallest leftover side.
bool maxrects_pack(const std::vector<std::pair<double, double>>& boxes, const std::vector<int>& order, double scale,
                   double margin, std::vector<PackedBox>& out) {
  struct Rect {
    double x, y, w, h;
  };
  // Boxes are grown by the margin on their right and top; the bin starts at the margin.
  std::vector<Rect> free = {{margin, margin, 1.0 - margin, 1.0 - margin}};
  for (int c : order) {
    double best_short = 1e300, best_long = 1e300;
    Rect best{0, 0, 0, 0};
    int best_turn = -1;
    for (int turn = 0; turn < 2; ++turn) {
      const double w = (turn ? boxes[c].second : boxes[c].first) * scale + margin;
      const double h = (turn ? boxes[c].first : boxes[c].second) * scale + margin;
      for (const Rect& f : free) {
        if (w > f.w || h > f.h) continue;
        const double s = std::min(f.w - w, f.h - h), l = std::max(f.w - w, f.h - h);
        if (s < best_short - 1e-12 || (s < best_short + 1e-12 && l < best_long - 1e-12))
          best_short = s, best_long = l, best = {f.x, f.y, w, h}, best_turn = turn;
      }
    }
    if (best_turn < 0) return false;
    out[c] = {best.x, best.y, best_turn == 1};
    // Split every free rectangle the new box overlaps into its (up to four) maximal remainders.
    std::vector<Rect> next;
    for (const Rect& f : free) {
      if (best.x >= f.x + f.w || best.x + best.w <= f.x || best.y >= f.y + f.h || best.y + best.h <= f.y) {
        next.push_back(f);
        continue;
      }
      if (best.x > f.x) next.push_back({f.x, f.y, best.x - f.x, f.h});
      if (best.x + best.w < f.x + f.w) next.push_back({best.x + best.w, f.y, f.x + f.w - best.x - best.w, f.h});
      if (best.y > f.y) next.push_back({f.x, f.y, f.w, best.y - f.y});
      if (best.y + best.h < f.y + f.h) next.push_back({f.x, best.y + best.h, f.w, f.y + f.h - best.y - best.h});
    }
    // Drop rectangles contained in another (keep the first of equal ones).
    free.clear();
    for (size_t i = 0; i < next.size(); ++i) {
      bool contained = false;
      for (size_t j = 0; j < next.size() && !contained; ++j) {
        if (i == j) continue;
        const Rect &a = next[i], &b = next[j];
        const bool inside = a.x >= b.x && a.y >= b.y && a.x + a.w <= b.x + b.w && a.y + a.h <= b.y + b.h;
        const bool same = a.x == b.x && a.y == b.y && a.w == b.w && a.h == b.h;
        contained = inside && (!same || j < i);
      }
      if (!contained) free.push_back(next[i]);
    }
  }
  return true;
}

}  // namespace

double pack_boxes(const std::vector<std::pair<double, double>>& boxes, double margin, std::vector<PackedBox>& placed) {
  const int nc = int(boxes.size());
  std::vector<int> order;
  for (int c = 0; c < nc; ++c)
    if (boxes[c].first > 0 && boxes[c].second > 0) order.push_back(c);
  placed.assign(nc, PackedBox{});
  if (order.empty()) return 1.0;
  // Largest scale at which the boxes fit, over a few orderings (by area, longer side, height, width) and
  // three placement rules (skyline lowest top, skyline least waste, MaxRects).
  auto pack = [&](const std::vector<int>& o, int rule, double scale) {
    return rule == 2 ? maxrects_pack(boxes, o, scale, margin, placed)
                     : skyline_pack(boxes, o, scale, margin, rule == 1, placed);
  };
  double lo = 0;
  std::vector<int> best_order = order;
  int best_rule = 0;
  for (int key = 0; key < 12; ++key) {
    const int rule = key / 4;
    auto size = [&](int c) {
      const auto [w, h] = boxes[c];
      const int k = key % 4;
      return k == 0 ? w * h : k == 1 ? std::max(w, h) : k == 2 ? h : w;
    };
    std::vector<int> o = order;
    std::stable_sort(o.begin(), o.end(), [&](int a, int b) { return size(a) > size(b); });
    double l = 0, h = 1;
    while (pack(o, rule, h)) h *= 2;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (l + h);
      (pack(o, rule, mid) ? l : h) = mid;
    }
    if (l > lo) lo = l, best_order = o, best_rule = rule;
  }
  if (!(lo > 0)) fail(ErrorCode::kInvalidArgument, "pack_boxes: the margins leave no room for the boxes");
  pack(best_order, best_rule, lo);
  return lo;
}

}  // namespace skirt::body
