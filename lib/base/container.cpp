// container.cpp: the tagged-section container (layout: magic[8] u32 version u32 count, then per
// section: u32 tag length, tag, u64 size, u32 crc32, bytes; then a u32 CRC-32 of everything before it).
// Little-endian hosts only (x86/ARM).
#include "base/container.hpp"

#include <cstring>

#include "base/crc32.hpp"
#include "base/error.hpp"
#include "base/fsutil.hpp"

namespace skirt {

namespace {
template <class T>
void put(std::vector<unsigned char>& out, T v) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
}  // namespace

void BinWriter::add(const std::string& tag, const void* data, size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  sections_.emplace_back(tag, std::vector<unsigned char>(p, p + bytes));
}

void BinWriter::save(const std::string& path, const char magic[8], uint32_t version) const {
  std::vector<unsigned char> out(magic, magic + 8);
  put<uint32_t>(out, version);
  put<uint32_t>(out, static_cast<uint32_t>(sections_.size()));
  for (const auto& [tag, data] : sections_) {
    put<uint32_t>(out, static_cast<uint32_t>(tag.size()));
    out.insert(out.end(), tag.begin(), tag.end());
    put<uint64_t>(out, data.size());
    put<uint32_t>(out, skirt::crc32(data.data(), data.size()));
    out.insert(out.end(), data.begin(), data.end());
  }
  put<uint32_t>(out, skirt::crc32(out.data(), out.size()));  // trailer: any damage, headers included, is caught
  write_file_atomic(path, out.data(), out.size());
}

BinReader::BinReader(const std::string& path, const char magic[8], uint32_t max_version, const char* what,
                     uint32_t min_version)
    : BinReader(read_file(path), path, magic, max_version, what, min_version) {}

BinReader::BinReader(std::vector<unsigned char> buf, const std::string& path, const char magic[8], uint32_t max_version,
                     const char* what, uint32_t min_version)
    : path_(path) {
  const std::string w = path + ": ";
  size_t pos = 0;
  if (buf.size() >= 16 && std::memcmp(buf.data(), magic, 8) == 0) {
    uint32_t version;
    std::memcpy(&version, &buf[8], 4);
    if (version > max_version)
      fail(ErrorCode::kVersion, w + std::string(what) + " format version " + std::to_string(version) +
                                    " was written by a newer skirt (this build reads up to version " +
                                    std::to_string(max_version) + "): upgrade skirt");
    if (version < min_version)
      fail(ErrorCode::kFormat, w + std::string(what) + " format version " + std::to_string(version) +
                                   " is older than this build reads (versions " + std::to_string(min_version) + " to " +
                                   std::to_string(max_version) + ")");
    uint32_t trailer;
    std::memcpy(&trailer, &buf[buf.size() - 4], 4);
    if (skirt::crc32(buf.data(), buf.size() - 4) != trailer)
      fail(ErrorCode::kFormat, w + "fails its CRC check (truncated or modified): the file is damaged");
    buf.resize(buf.size() - 4);
  }
  auto need = [&](size_t n, const std::string& where) {
    if (pos + n > buf.size()) fail(ErrorCode::kFormat, w + "truncated (" + where + "): the file is damaged");
  };
  auto get32 = [&](const std::string& where) {
    need(4, where);
    uint32_t v;
    std::memcpy(&v, &buf[pos], 4);
    pos += 4;
    return v;
  };
  need(8, "magic");
  if (std::memcmp(buf.data(), magic, 8) != 0)
    fail(ErrorCode::kFormat, w + "not a skirt " + what + " file (bad magic number)");
  pos = 8;
  version_ = get32("version");
  if (version_ > max_version)
    fail(ErrorCode::kVersion, w + std::string(what) + " format version " + std::to_string(version_) +
                                  " was written by a newer skirt (this build reads up to version " +
                                  std::to_string(max_version) + "): upgrade skirt");
  const uint32_t count = get32("section count");
  for (uint32_t s = 0; s < count; ++s) {
    const uint32_t tl = get32("section tag");
    if (tl > 64) fail(ErrorCode::kFormat, w + "section " + std::to_string(s) + " has a bad tag: the file is damaged");
    need(tl, "section tag");
    const std::string tag(reinterpret_cast<const char*>(&buf[pos]), tl);
    pos += tl;
    need(12, "section '" + tag + "' header");
    uint64_t size;
    std::memcpy(&size, &buf[pos], 8);
    pos += 8;
    const uint32_t c = get32("section '" + tag + "' header");
    if (size > buf.size() - pos)
      fail(ErrorCode::kFormat, w + "section '" + tag + "' is truncated: the file is damaged");
    if (skirt::crc32(&buf[pos], size) != c)
      fail(ErrorCode::kFormat, w + "section '" + tag + "' fails its CRC check: the file is damaged");
    sections_[tag].assign(buf.begin() + pos, buf.begin() + pos + size);
    pos += size;
  }
}

const std::vector<unsigned char>& BinReader::bytes(const std::string& tag) const {
  auto it = sections_.find(tag);
  if (it == sections_.end()) fail(ErrorCode::kFormat, path_ + ": missing section '" + tag + "'");
  return it->second;
}

std::string BinReader::text(const std::string& tag) const {
  const auto& b = bytes(tag);
  return std::string(b.begin(), b.end());
}

std::vector<float> BinReader::floats(const std::string& tag) const {
  const auto& b = bytes(tag);
  if (b.size() % 4) fail(ErrorCode::kFormat, path_ + ": section '" + tag + "' has a partial float");
  std::vector<float> v(b.size() / 4);
  if (!b.empty()) std::memcpy(v.data(), b.data(), b.size());  // an empty vector's data() may be null
  return v;
}

std::vector<int> BinReader::ints(const std::string& tag) const {
  const auto& b = bytes(tag);
  if (b.size() % 4) fail(ErrorCode::kFormat, path_ + ": section '" + tag + "' has a partial int");
  std::vector<int> v(b.size() / 4);
  if (!b.empty()) std::memcpy(v.data(), b.data(), b.size());  // an empty vector's data() may be null
  return v;
}

}  // namespace skirt
