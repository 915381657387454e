// outfits.hpp: the outfits of one avatar (POP/SkiRT's n_outfits): shared networks, and per outfit
// its auto-decoded codes (the fine stage's UV feature map z_fine, the coarse stage's global code
// z_coarse), its canonical coarse points and the field's weights there. The avatar's network stores
// always hold the selected outfit's codes, so everything that animates an avatar works unchanged on
// whichever outfit is selected. Plus CodeBank, which swaps the codes (and their Adam moments) of
// several outfits through one network store during training.
#pragma once

#include <string>
#include <vector>

#include "model/avatar.hpp"
#include "nn/adam.hpp"
#include "nn/params.hpp"

namespace skirt::model {

// An outfit's name: 1..64 characters of [A-Za-z0-9_.-]. Throws kInvalidArgument naming `what`.
void check_outfit_name(const std::string& name, const std::string& what);

// The outfit names of an avatar, the selected one first; a file without an outfit list (written
// before multi-outfit training) has one outfit, named by its meta "outfit" or "default".
std::vector<std::string> outfit_names(const Avatar& a);
// Makes `name` the selected outfit (its codes into the stores, its coarse points and field weights).
// Throws kInvalidArgument listing the avatar's outfits when there is none of that name.
void select_outfit(Avatar& a, const std::string& name);
// Appends an outfit (name checked and unique, code sizes those of the avatar's stores); it is not
// selected. For an avatar without an outfit list, its single outfit is listed first.
void add_outfit(Avatar& a, Outfit o);
// The selected outfit's data as an Outfit (for an avatar without an outfit list, too).
Outfit current_outfit(const Avatar& a);

// A fresh code of n floats, N(0, 0.01) (the reference's init of z_fine and z_coarse), from a seed.
std::vector<float> random_code(size_t n, uint32_t seed);

// The codes of several outfits in one network store: outfit k's code range [off, off + n) and its
// Adam moments live in the store only while it is active; the others wait in a device buffer, so
// switching outfits is six device-to-device copies (no host round-trip inside the training loop).
class CodeBank {
 public:
  // codes: one initial code per outfit (n floats each); outfit 0 is put in the store's range.
  CodeBank(Runtime& rt, nn::ParameterStore& store, size_t off, size_t n, const std::vector<std::vector<float>>& codes);
  int size() const { return k_; }
  int active() const { return active_; }
  // Parks the active outfit's code and moments in the bank and brings outfit k's into the store.
  void activate(Runtime& rt, nn::Adam& adam, int k);
  // Parks the active outfit's code and moments in the bank (before a checkpoint; they stay active).
  void sync(Runtime& rt, nn::Adam& adam);
  // Writes outfit k's code into the store (no moments), for inference after training.
  void load_code(Runtime& rt, int k);
  // Everything as one float vector ([code][m][v] per outfit) and back, for checkpoints.
  std::vector<float> pack(Runtime& rt) const;
  void unpack(Runtime& rt, const std::vector<float>& v, int active);

 private:
  // Copies outfit k's slot part (0 code, 1 m, 2 v) to (to_bank) or from the store / Adam buffer `mem`.
  void move(Runtime& rt, cl_mem mem, int k, int part, bool to_bank);
  nn::ParameterStore& store_;
  size_t off_, n_;
  int k_ = 0, active_ = 0;
  Buffer bank_;  // [k][code | m | v], n floats each
};

}  // namespace skirt::model
