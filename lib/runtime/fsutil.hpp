// fsutil.hpp: file helpers every room shares: whole-file reads and atomic writes (a temp file in the
// same folder, flushed, then renamed over the target, so readers never see a half-written file).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace skirt {

// Reads a whole file; throws Error(kIo) naming the path when it cannot.
std::vector<unsigned char> read_file(const std::string& path);

// Writes `bytes` to `path` atomically (temp + rename). Throws Error(kIo) and leaves nothing behind on failure.
void write_file_atomic(const std::string& path, const void* data, size_t bytes);
inline void write_file_atomic(const std::string& path, const std::string& s) {
  write_file_atomic(path, s.data(), s.size());
}

// Creates a folder and its parents; returns false (no throw) when it cannot.
bool make_dirs(const std::string& path);

}  // namespace skirt
