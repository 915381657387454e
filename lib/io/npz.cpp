// npz.cpp: .npz archives (np.savez / np.savez_compressed): a zip of `<key>.npy` entries, read into a map
// with object arrays skipped, and written atomically.
#include <utility>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/npy.hpp"
#include "io/zip.hpp"

namespace skirt::io {

std::map<std::string, NpyArray> read_npz(const std::string& path, std::vector<std::string>* skipped) {
  const std::vector<unsigned char> bytes = read_file(path);
  return parse_npz(bytes.data(), bytes.size(), path, skipped);
}

std::map<std::string, NpyArray> parse_npz(const unsigned char* bytes, size_t n, const std::string& path,
                                          std::vector<std::string>* skipped) {
  std::map<std::string, NpyArray> out;
  for_each_zip_entry(bytes, n, path, [&](const std::string& name, std::vector<unsigned char>& data) {
    const bool is_npy = name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0;
    const std::string key = is_npy ? name.substr(0, name.size() - 4) : name;
    if (!is_npy) {
      if (skipped) skipped->push_back(key);
      return;
    }
    const std::string where = path + ": entry '" + key + "'";
    // Object arrays (pickles, e.g. SMPL-X joint2num) are never unpickled; strings carry no geometry.
    if (!npy_is_numeric(parse_npy_header(data.data(), data.size(), where))) {
      if (skipped) skipped->push_back(key);
      return;
    }
    NpyArray a = parse_npy(data.data(), data.size(), where);
    if (!out.emplace(key, std::move(a)).second) {
      fail(ErrorCode::kFormat, where + ": key appears twice");
    }
  });
  return out;
}

void write_npz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool compress) {
  std::vector<ZipEntry> entries;
  entries.reserve(arrays.size());
  for (const auto& [key, array] : arrays) {
    if (key.empty()) fail(ErrorCode::kInvalidArgument, path + ": empty array name");
    entries.push_back(ZipEntry{key + ".npy", serialize_npy(array)});
  }
  const std::vector<unsigned char> bytes = write_zip(entries, compress);
  write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace skirt::io
