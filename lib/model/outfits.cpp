// outfits.cpp: selecting and adding outfits of an avatar, and the training's code bank.
#include "model/outfits.hpp"

#include <algorithm>
#include <random>

#include "base/error.hpp"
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
  std::mt19937 g(seed);
  std::normal_distribution<float> d(0.f, 0.01f);
  std::vector<float> c(n);
  for (auto& x : c) x = d(g);
  return c;
}

void CodeBank::load_code(Runtime& rt, int k) {
  require(k >= 0 && k < size(), ErrorCode::kInvalidArgument, "CodeBank::load_code: no such outfit");
  if (n_ == 0) return;
  auto p = store_.get(rt);
  std::copy(codes_[k].begin(), codes_[k].end(), p.begin() + off_);
  store_.set(rt, p);
}

CodeBank::CodeBank(Runtime& rt, nn::ParameterStore& store, size_t off, size_t n, std::vector<std::vector<float>> codes)
    : store_(store), off_(off), n_(n), codes_(std::move(codes)) {
  require(!codes_.empty(), ErrorCode::kInvalidArgument, "CodeBank: no codes");
  for (const auto& c : codes_) require(c.size() == n, ErrorCode::kInvalidSize, "CodeBank: code size");
  m_.assign(codes_.size(), std::vector<float>(n, 0.f));
  v_ = m_;
  if (n_ == 0) return;
  auto p = store_.get(rt);
  std::copy(codes_[0].begin(), codes_[0].end(), p.begin() + off_);
  store_.set(rt, p);
}

void CodeBank::sync(Runtime& rt, nn::Adam& adam) {
  if (n_ == 0) return;
  const auto p = store_.get(rt);
  const auto mv = adam.get_state(rt);
  const size_t P = p.size();
  std::copy(p.begin() + off_, p.begin() + off_ + n_, codes_[active_].begin());
  std::copy(mv.begin() + off_, mv.begin() + off_ + n_, m_[active_].begin());
  std::copy(mv.begin() + P + off_, mv.begin() + P + off_ + n_, v_[active_].begin());
}

void CodeBank::activate(Runtime& rt, nn::Adam& adam, int k) {
  require(k >= 0 && k < size(), ErrorCode::kInvalidArgument, "CodeBank::activate: no such outfit");
  if (k == active_ || n_ == 0) {
    active_ = k;
    return;
  }
  sync(rt, adam);
  auto p = store_.get(rt);
  auto mv = adam.get_state(rt);
  const size_t P = p.size();
  std::copy(codes_[k].begin(), codes_[k].end(), p.begin() + off_);
  std::copy(m_[k].begin(), m_[k].end(), mv.begin() + off_);
  std::copy(v_[k].begin(), v_[k].end(), mv.begin() + P + off_);
  store_.set(rt, p);
  adam.set_state(rt, mv, adam.steps());
  active_ = k;
}

std::vector<float> CodeBank::pack() const {
  std::vector<float> out;
  for (size_t k = 0; k < codes_.size(); ++k)
    for (const auto* v : {&codes_[k], &m_[k], &v_[k]}) out.insert(out.end(), v->begin(), v->end());
  return out;
}

void CodeBank::unpack(const std::vector<float>& v, int active) {
  require(v.size() == codes_.size() * 3 * n_ && active >= 0 && active < size(), ErrorCode::kInvalidSize,
          "CodeBank::unpack: size");
  size_t at = 0;
  for (size_t k = 0; k < codes_.size(); ++k)
    for (auto* d : {&codes_[k], &m_[k], &v_[k]}) {
      std::copy(v.begin() + at, v.begin() + at + n_, d->begin());
      at += n_;
    }
  active_ = active;
}

}  // namespace skirt::model
