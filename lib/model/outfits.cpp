// outfits.cpp: selecting and adding outfits of an avatar, and the training's code bank.
#include "model/outfits.hpp"

#include <algorithm>

#include "base/error.hpp"
#include "base/rng.hpp"
#include "model/subject.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

void check_outfit_name(const std::string& name, const std::string& what) {
  const bool ok = !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           c == '.';
  });
  if (!ok)
    fail(ErrorCode::kInvalidArgument,
         what + " '" + name + "' is not a valid outfit name (1 to 64 characters of A-Z a-z 0-9 _ . -)");
}

std::vector<std::string> outfit_names(const Avatar& a) {
  if (a.outfits.empty()) {
    const auto it = a.meta.find("outfit");
    return {it != a.meta.end() && it->is_string() ? it->get<std::string>() : "default"};
  }
  std::vector<std::string> n;
  for (const auto& o : a.outfits) n.push_back(o.name);
  return n;
}

void select_outfit(Avatar& a, const std::string& name) {
  const auto names = outfit_names(a);
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    fail(ErrorCode::kInvalidArgument, "the avatar has no outfit '" + name + "' (its outfits: " + list + ")");
  }
  if (a.outfits.empty()) return;
  const int k = static_cast<int>(it - names.begin());
  const Outfit& o = a.outfits[k];
  const CodeLayout& l = a.code_layout;
  std::copy(o.z_fine.begin(), o.z_fine.end(), a.params.begin() + l.fine_off);
  if (l.coarse_n) std::copy(o.z_coarse.begin(), o.z_coarse.end(), a.coarse_params.begin() + l.coarse_off);
  a.coarse_points = o.coarse_points;
  a.w_field = o.w_field;
  a.outfit = k;
}

Outfit current_outfit(const Avatar& a) {
  if (!a.outfits.empty()) return a.outfits[a.outfit];
  fail(ErrorCode::kUnsupported, "current_outfit: the avatar has no outfit list");
}

void add_outfit(Avatar& a, Outfit o) {
  check_outfit_name(o.name, "the new outfit's name");
  require(!a.outfits.empty(), ErrorCode::kInvalidArgument, "add_outfit: the avatar has no outfit list");
  for (const auto& n : outfit_names(a))
    if (n == o.name)
      fail(ErrorCode::kInvalidArgument, "the avatar already has an outfit named '" + o.name + "': pick another name");
  const Outfit& ref = a.outfits.front();
  require(o.z_fine.size() == ref.z_fine.size() && o.z_coarse.size() == ref.z_coarse.size() &&
              o.coarse_points.size() == ref.coarse_points.size() && o.w_field.size() == ref.w_field.size(),
          ErrorCode::kInvalidSize, "add_outfit: the new outfit's sizes differ from the avatar's");
  a.outfits.push_back(std::move(o));
}

std::vector<float> random_code(size_t n, uint32_t seed) {
  Rng g(seed);
  std::vector<float> c(n);
  for (auto& x : c) x = 0.01f * g.normal();
  return c;
}

CodeBank::CodeBank(Runtime& rt, nn::ParameterStore& store, size_t off, size_t n,
                   const std::vector<std::vector<float>>& codes)
    : store_(store), off_(off), n_(n), k_(static_cast<int>(codes.size())) {
  require(!codes.empty(), ErrorCode::kInvalidArgument, "CodeBank: no codes");
  std::vector<float> all(codes.size() * 3 * n, 0.f);  // moments start at zero
  for (size_t k = 0; k < codes.size(); ++k) {
    require(codes[k].size() == n, ErrorCode::kInvalidSize, "CodeBank: code size");
    std::copy(codes[k].begin(), codes[k].end(), all.begin() + k * 3 * n);
  }
  if (n_ == 0) return;
  bank_ = Buffer::from(rt, all);
  move(rt, store_.params(), 0, 0, false);
}

void CodeBank::move(Runtime& rt, cl_mem mem, int k, int part, bool to_bank) {
  const size_t slot = (static_cast<size_t>(k) * 3 + part) * n_ * sizeof(float), at = off_ * sizeof(float);
  if (to_bank)
    copy_device(rt, mem, at, bank_.mem(), slot, n_ * sizeof(float));
  else
    copy_device(rt, bank_.mem(), slot, mem, at, n_ * sizeof(float));
}

void CodeBank::sync(Runtime& rt, nn::Adam& adam) {
  if (n_ == 0) return;
  move(rt, store_.params(), active_, 0, true);
  move(rt, adam.first_moment(), active_, 1, true);
  move(rt, adam.second_moment(), active_, 2, true);
}

void CodeBank::activate(Runtime& rt, nn::Adam& adam, int k) {
  require(k >= 0 && k < size(), ErrorCode::kInvalidArgument, "CodeBank::activate: no such outfit");
  if (k == active_ || n_ == 0) {
    active_ = k;
    return;
  }
  sync(rt, adam);
  move(rt, store_.params(), k, 0, false);
  move(rt, adam.first_moment(), k, 1, false);
  move(rt, adam.second_moment(), k, 2, false);
  active_ = k;
}

void CodeBank::load_code(Runtime& rt, int k) {
  require(k >= 0 && k < size(), ErrorCode::kInvalidArgument, "CodeBank::load_code: no such outfit");
  if (n_ > 0) move(rt, store_.params(), k, 0, false);
}

std::vector<float> CodeBank::pack(Runtime& rt) const { return n_ > 0 ? bank_.to_vector(rt) : std::vector<float>(); }

void CodeBank::unpack(Runtime& rt, const std::vector<float>& v, int active) {
  require(v.size() == static_cast<size_t>(k_) * 3 * n_ && active >= 0 && active < size(), ErrorCode::kInvalidSize,
          "CodeBank::unpack: size");
  if (n_ > 0) bank_.write(rt, v.data(), v.size() * sizeof(float));
  active_ = active;
}

}  // namespace skirt::model
