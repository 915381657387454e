// container.hpp: the one container of skirt's versioned binary files (avatars, checkpoints, the LBS-field
// cache): an 8-byte magic, a format version, then tagged sections each with its size and CRC-32. Readers
// refuse a newer version (kVersion) and any damage (kFormat: bad magic, truncation, CRC mismatch) with a
// message naming the file and the section. Writers go through write_file_atomic.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace skirt {

class BinWriter {
 public:
  void add(const std::string& tag, const void* data, size_t bytes);
  void add(const std::string& tag, const std::string& text) { add(tag, text.data(), text.size()); }
  void add(const std::string& tag, const std::vector<float>& v) { add(tag, v.data(), v.size() * sizeof(float)); }
  void add(const std::string& tag, const std::vector<int>& v) { add(tag, v.data(), v.size() * sizeof(int)); }
  // Writes magic, version and the sections atomically.
  void save(const std::string& path, const char magic[8], uint32_t version) const;

 private:
  std::vector<std::pair<std::string, std::vector<unsigned char>>> sections_;
};

class BinReader {
 public:
  // Reads and verifies the whole file; the formats this build understands are min_version..max_version
  // (an older one is refused as kFormat naming its version, before anything else is read).
  BinReader(const std::string& path, const char magic[8], uint32_t max_version, const char* what,
            uint32_t min_version = 1);
  // The same from the file's bytes in memory; `where` names it in errors.
  BinReader(std::vector<unsigned char> bytes, const std::string& where, const char magic[8], uint32_t max_version,
            const char* what, uint32_t min_version = 1);
  uint32_t version() const { return version_; }
  bool has(const std::string& tag) const { return sections_.count(tag) != 0; }
  const std::vector<unsigned char>& bytes(const std::string& tag) const;
  std::string text(const std::string& tag) const;
  std::vector<float> floats(const std::string& tag) const;
  std::vector<int> ints(const std::string& tag) const;

 private:
  std::string path_;
  uint32_t version_ = 0;
  std::map<std::string, std::vector<unsigned char>> sections_;
};

}  // namespace skirt
