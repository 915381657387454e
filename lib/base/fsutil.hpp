// fsutil.hpp: file helpers every room shares: whole-file reads and atomic writes (a temp file in the
// same folder, flushed, then renamed over the target, so readers never see a half-written file).
// Every reader of a user-supplied path goes through read_file: it opens nothing but regular files of
// bounded size, so a directory, a FIFO, a device such as /dev/zero or a huge file gives an error
// instead of a hang or unbounded memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace skirt {

// The largest file read_file accepts by default (the biggest inputs, SMPL-X models and paper-sized
// avatars, are a few hundred MB).
constexpr uint64_t kMaxReadBytes = uint64_t(4) << 30;

// Reads a whole regular file of at most max_bytes. Throws Error(kIo) naming the path when it cannot be
// opened or read, is not a regular file (directory, FIFO, device, socket) or is larger than max_bytes.
std::vector<unsigned char> read_file(const std::string& path, uint64_t max_bytes = kMaxReadBytes);

// True when `path` names a regular file (following links); never blocks, never throws.
bool is_regular_file(const std::string& path);

// Writes `bytes` to `path` atomically (temp + rename). Throws Error(kIo) and leaves nothing behind on failure.
// The temp file is `path` + ".tmp.<pid>.<n>"; a writer killed mid-write leaves it behind (see below).
void write_file_atomic(const std::string& path, const void* data, size_t bytes);
inline void write_file_atomic(const std::string& path, const std::string& s) {
  write_file_atomic(path, s.data(), s.size());
}

// Removes the temp files of write_file_atomic in `dir` whose name ends in `suffix` + ".tmp.<pid>.<n>"
// and whose writer process no longer runs (killed mid-write). Returns how many it removed; never throws.
int remove_stale_temp_files(const std::string& dir, const std::string& suffix);

// Creates a folder and its parents; returns false (no throw) when it cannot.
bool make_dirs(const std::string& path);

}  // namespace skirt
