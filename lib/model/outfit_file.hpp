// outfit_file.hpp: the avatar file's outfit sections (optional; files from before multi-outfit
// training have none): "outfits" (JSON: names, the selected index, the code layout) and the
// per-outfit floats concatenated in "outfit_z_fine", "outfit_z_coarse", "outfit_coarse_points",
// "outfit_w_field" (equal sizes per outfit).
#pragma once

#include <string>

#include "base/container.hpp"
#include "model/avatar.hpp"

namespace skirt::model {

void save_outfits(BinWriter& w, const Avatar& a);
// Reads and checks the sections against the avatar's stores (a.params, a.coarse_params, Q):
// kFormat naming the file on any inconsistency.
void load_outfits(const BinReader& r, const std::string& path, Avatar& a);

}  // namespace skirt::model
