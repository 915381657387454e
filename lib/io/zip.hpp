// zip.hpp: the small subset of the ZIP format that .npz archives use: stored (method 0) and deflated
// (method 8) entries, zip64 sizes and offsets, CRC-32 checked on read. No encryption, no multi-disk.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace skirt::io {

struct ZipEntry {
  std::string name;
  std::vector<unsigned char> data;  // uncompressed bytes
};

// Calls visit(name, data) for every file entry in central-directory order (folder entries, whose names
// end in '/', are skipped). Throws Error(kFormat) naming `where` and the entry on any damage.
void for_each_zip_entry(const unsigned char* bytes, size_t n, const std::string& where,
                        const std::function<void(const std::string&, std::vector<unsigned char>&)>& visit);

// Builds an archive in memory. `compress` deflates every entry; zip64 records are written when a size or
// offset needs them, or always with force_zip64 (as Python's zipfile does for np.savez; also used by tests).
// Entry times are fixed (1980-01-01) so equal inputs give identical bytes.
std::vector<unsigned char> write_zip(const std::vector<ZipEntry>& entries, bool compress, bool force_zip64 = false);

}  // namespace skirt::io
