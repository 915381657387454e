// zip.cpp: ZIP reading (end record, zip64 end record, central directory, local headers, raw inflate,
// CRC-32) and writing (stored or deflated entries, zip64 when needed) over zlib.
#include "io/zip.hpp"

#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <set>

#include "base/crc32.hpp"
#include "base/error.hpp"
#include "io/byte_order.hpp"

namespace skirt::io {
namespace {

constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50, kZip64LocatorSig = 0x07064b50;
constexpr uint32_t k32 = 0xFFFFFFFFu;
constexpr uint16_t k16 = 0xFFFF, kDosDate1980 = (0 << 9) | (1 << 5) | 1;

std::string hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

// Bounds-checked little-endian reads from the archive.
class Cursor {
 public:
  Cursor(const unsigned char* p, size_t n, const std::string& where) : p_(p), n_(n), where_(where) {}
  bool has(uint64_t off, uint64_t len) const { return off <= n_ && len <= n_ - off; }
  void need(uint64_t off, uint64_t len, const std::string& what) const {
    if (!has(off, len)) fail(ErrorCode::kFormat, where_ + ": " + what + " lies past the end of the file (truncated?)");
  }
  uint16_t u16(uint64_t off) const { return load_le<uint16_t>(p_ + off); }
  uint32_t u32(uint64_t off) const { return load_le<uint32_t>(p_ + off); }
  uint64_t u64(uint64_t off) const { return load_le<uint64_t>(p_ + off); }
  const unsigned char* at(uint64_t off) const { return p_ + off; }
  size_t size() const { return n_; }

 private:
  const unsigned char* p_;
  size_t n_;
  const std::string& where_;
};

// Inflates raw deflate data into `out`, whose size the central directory declared; zlib windows are uInt,
// so large entries are fed in chunks.
void inflate_raw(const unsigned char* in, size_t in_n, std::vector<unsigned char>& out, const std::string& what) {
  z_stream zs{};
  if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) fail(ErrorCode::kInternal, what + ": inflateInit2 failed");
  size_t in_left = in_n, out_left = out.size();
  zs.next_in = const_cast<Bytef*>(in);
  zs.next_out = out.data();
  std::string problem;
  for (;;) {
    if (zs.avail_in == 0 && in_left > 0) {
      zs.avail_in = static_cast<uInt>(std::min<size_t>(in_left, UINT_MAX));
      in_left -= zs.avail_in;
    }
    if (zs.avail_out == 0 && out_left > 0) {
      zs.avail_out = static_cast<uInt>(std::min<size_t>(out_left, UINT_MAX));
      out_left -= zs.avail_out;
    }
    const int rc = inflate(&zs, Z_NO_FLUSH);
    if (rc == Z_STREAM_END) break;
    if (rc == Z_OK) continue;
    if (rc == Z_BUF_ERROR && zs.avail_in == 0 && in_left == 0) {
      problem = "deflate data is truncated";
    } else if (rc == Z_BUF_ERROR && zs.avail_out == 0 && out_left == 0) {
      problem = "inflates to more than the declared " + std::to_string(out.size()) + " bytes";
    } else if (rc == Z_BUF_ERROR) {
      continue;
    } else {
      problem = std::string("deflate data is corrupt") + (zs.msg ? std::string(" (") + zs.msg + ")" : "");
    }
    break;
  }
  const size_t produced = out.size() - out_left - zs.avail_out;
  inflateEnd(&zs);
  if (!problem.empty()) fail(ErrorCode::kFormat, what + ": " + problem);
  if (produced != out.size()) {
    fail(ErrorCode::kFormat, what + ": inflates to " + std::to_string(produced) +
                                 " bytes, central directory declares " + std::to_string(out.size()));
  }
}

std::vector<unsigned char> deflate_raw(const std::vector<unsigned char>& in) {
  z_stream zs{};
  if (deflateInit2(&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    fail(ErrorCode::kInternal, "zip: deflateInit2 failed");
  }
  std::vector<unsigned char> out;
  std::vector<unsigned char> buf(1 << 16);
  size_t in_left = in.size();
  zs.next_in = const_cast<Bytef*>(in.data());
  int rc = Z_OK;
  do {
    const uInt ai = static_cast<uInt>(std::min<size_t>(in_left, UINT_MAX));
    zs.avail_in = ai;
    const int flush = in_left == ai ? Z_FINISH : Z_NO_FLUSH;
    do {
      zs.next_out = buf.data();
      zs.avail_out = static_cast<uInt>(buf.size());
      rc = deflate(&zs, flush);
      out.insert(out.end(), buf.data(), buf.data() + (buf.size() - zs.avail_out));
    } while (zs.avail_out == 0);
    in_left -= ai - zs.avail_in;
  } while (rc != Z_STREAM_END && rc >= 0);
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) fail(ErrorCode::kInternal, "zip: deflate failed");
  return out;
}

struct Builder {
  std::vector<unsigned char> b;
  void u16(uint16_t v) {
    unsigned char t[2];
    store_le(t, v);
    b.insert(b.end(), t, t + 2);
  }
  void u32(uint32_t v) {
    unsigned char t[4];
    store_le(t, v);
    b.insert(b.end(), t, t + 4);
  }
  void u64(uint64_t v) {
    unsigned char t[8];
    store_le(t, v);
    b.insert(b.end(), t, t + 8);
  }
  void bytes(const void* p, size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    b.insert(b.end(), c, c + n);
  }
};

}  // namespace

void for_each_zip_entry(const unsigned char* bytes, size_t n, const std::string& where,
                        const std::function<void(const std::string&, std::vector<unsigned char>&)>& visit) {
  Cursor c(bytes, n, where);
  if (n < 22) fail(ErrorCode::kFormat, where + ": not a zip archive (only " + std::to_string(n) + " bytes)");
  // The end-of-central-directory record sits in the last 22 + 65535 (comment) bytes.
  size_t eocd = SIZE_MAX;
  for (size_t off = n - 22 + 1; off-- > 0 && n - off <= 22 + 65535;) {
    if (c.u32(off) == kEndSig) {
      eocd = off;
      break;
    }
  }
  if (eocd == SIZE_MAX) {
    const bool local = n >= 4 && c.u32(0) == kLocalSig;
    fail(ErrorCode::kFormat, where + (local ? ": zip end record missing (file truncated?)"
                                            : ": not a zip archive (bad magic, no end-of-central-directory record)"));
  }
  uint64_t count = c.u16(eocd + 10), cd_size = c.u32(eocd + 12), cd_off = c.u32(eocd + 16);
  uint64_t disk = c.u16(eocd + 4), cd_disk = c.u16(eocd + 6);
  // zip64: a locator just before the end record points at the zip64 end record with 64-bit fields. Its
  // values replace the classic ones, disk numbers included: writers may saturate those at 0xFFFF ("see
  // the zip64 record", APPNOTE 4.4.1.4), which numpy, Python's zipfile and unzip all read.
  if (eocd >= 20 && c.u32(eocd - 20) == kZip64LocatorSig) {
    const uint64_t loc = eocd - 20, z = c.u64(loc + 8);
    c.need(z, 56, "zip64 end record");
    if (c.u32(z) != kZip64EndSig) fail(ErrorCode::kFormat, where + ": bad zip64 end record signature");
    if (c.u32(loc + 4) != 0 || c.u32(loc + 16) > 1)
      fail(ErrorCode::kFormat, where + ": multi-disk zip not supported (zip64 locator names " +
                                   std::to_string(c.u32(loc + 16)) + " disks)");
    disk = c.u32(z + 16);
    cd_disk = c.u32(z + 20);
    count = c.u64(z + 32);
    cd_size = c.u64(z + 40);
    cd_off = c.u64(z + 48);
  } else if (count == k16 || cd_size == k32 || cd_off == k32 || disk == k16 || cd_disk == k16) {
    fail(ErrorCode::kFormat, where + ": zip64 archive without a zip64 end-of-central-directory locator");
  }
  if (disk != 0 || cd_disk != 0) fail(ErrorCode::kFormat, where + ": multi-disk zip not supported");
  c.need(cd_off, cd_size, "central directory");

  std::set<std::string> seen;
  uint64_t off = cd_off;
  for (uint64_t i = 0; i < count; ++i) {
    const std::string entry_no = "central directory entry " + std::to_string(i);
    c.need(off, 46, entry_no);
    if (c.u32(off) != kCentralSig) fail(ErrorCode::kFormat, where + ": " + entry_no + ": bad signature");
    const uint16_t flags = c.u16(off + 8), method = c.u16(off + 10);
    const uint32_t crc = c.u32(off + 16);
    uint64_t csize = c.u32(off + 20), usize = c.u32(off + 24);
    const uint16_t name_len = c.u16(off + 28), extra_len = c.u16(off + 30), comment_len = c.u16(off + 32);
    uint64_t local = c.u32(off + 42);
    c.need(off + 46, uint64_t(name_len) + extra_len + comment_len, entry_no);
    const std::string name(reinterpret_cast<const char*>(c.at(off + 46)), name_len);
    const std::string what = where + ": entry '" + name + "'";
    // zip64 extra field (id 1): 64-bit values for exactly the fields saturated at 0xFFFFFFFF, in this order.
    for (uint64_t e = off + 46 + name_len, end = e + extra_len; e + 4 <= end;) {
      const uint16_t id = c.u16(e), len = c.u16(e + 2);
      if (e + 4 + len > end) fail(ErrorCode::kFormat, what + ": extra field overruns its header");
      if (id == 1) {
        uint64_t p = e + 4, stop = e + 4 + len;
        auto take = [&](uint64_t& field) {
          if (p + 8 > stop) fail(ErrorCode::kFormat, what + ": zip64 extra field too short");
          field = c.u64(p);
          p += 8;
        };
        if (usize == k32) take(usize);
        if (csize == k32) take(csize);
        if (local == k32) take(local);
      }
      e += 4 + len;
    }
    off += 46 + uint64_t(name_len) + extra_len + comment_len;
    if (!seen.insert(name).second) fail(ErrorCode::kFormat, what + ": duplicate entry name");
    if (!name.empty() && name.back() == '/') continue;
    if (flags & 1) fail(ErrorCode::kFormat, what + ": encrypted entries are not supported");
    if (method != 0 && method != 8) {
      fail(ErrorCode::kFormat,
           what + ": compression method " + std::to_string(method) + " not supported (only stored and deflate)");
    }
    c.need(local, 30, "entry '" + name + "' local header");
    if (c.u32(local) != kLocalSig) fail(ErrorCode::kFormat, what + ": bad local header signature");
    const uint64_t data = local + 30 + c.u16(local + 26) + c.u16(local + 28);
    c.need(data, csize, "entry '" + name + "' data");
    // Check sizes before allocating, so a damaged header cannot ask for terabytes: inflating never yields
    // more than 1032 bytes per deflated byte.
    if (method == 0 && csize != usize) {
      fail(ErrorCode::kFormat,
           what + ": stored entry has compressed size " + std::to_string(csize) + " != size " + std::to_string(usize));
    }
    if (method == 8 && usize > csize * 1032 + 64) {
      fail(ErrorCode::kFormat, what + ": declared size " + std::to_string(usize) + " is impossible for " +
                                   std::to_string(csize) + " deflated bytes");
    }
    std::vector<unsigned char> out(static_cast<size_t>(usize));
    if (method == 0) {
      std::copy(c.at(data), c.at(data) + usize, out.begin());
    } else {
      inflate_raw(c.at(data), static_cast<size_t>(csize), out, what);
    }
    const uint32_t got = skirt::crc32(out.data(), out.size());
    if (got != crc) {
      fail(ErrorCode::kFormat,
           what + ": CRC-32 mismatch (stored " + hex32(crc) + ", computed " + hex32(got) + "): the archive is damaged");
    }
    visit(name, out);
  }
}

std::vector<unsigned char> write_zip(const std::vector<ZipEntry>& entries, bool compress, bool force_zip64) {
  Builder out, cd;
  for (const ZipEntry& e : entries) {
    if (e.name.empty() || e.name.size() > 65535) fail(ErrorCode::kInvalidArgument, "zip: bad entry name length");
    const uint32_t crc = skirt::crc32(e.data.data(), e.data.size());
    std::vector<unsigned char> packed;
    if (compress) packed = deflate_raw(e.data);
    const std::vector<unsigned char>& body = compress ? packed : e.data;
    const uint64_t usize = e.data.size(), csize = body.size(), local = out.b.size();
    const bool z64 = force_zip64 || usize >= k32 || csize >= k32 || local >= k32;
    const uint16_t needed = z64 ? 45 : 20;
    const bool utf8 = std::any_of(e.name.begin(), e.name.end(), [](char ch) { return (ch & 0x80) != 0; });
    const uint16_t flags = utf8 ? 0x0800 : 0;
    const uint16_t method = compress ? 8 : 0;
    // The fields the local header and the central record share, from "version needed" to the extra
    // field's length (zip64_extra: that length when the zip64 field is present).
    auto put_common = [&](Builder& b, uint16_t zip64_extra) {
      b.u16(needed);
      b.u16(flags);
      b.u16(method);
      b.u16(0);
      b.u16(kDosDate1980);
      b.u32(crc);
      b.u32(z64 ? k32 : static_cast<uint32_t>(csize));
      b.u32(z64 ? k32 : static_cast<uint32_t>(usize));
      b.u16(static_cast<uint16_t>(e.name.size()));
      b.u16(z64 ? zip64_extra : 0);
    };
    // Local header; with zip64 both sizes move to the extra field.
    out.u32(kLocalSig);
    put_common(out, 20);
    out.bytes(e.name.data(), e.name.size());
    if (z64) {
      out.u16(1);
      out.u16(16);
      out.u64(usize);
      out.u64(csize);
    }
    out.bytes(body.data(), body.size());
    // Central directory record.
    cd.u32(kCentralSig);
    cd.u16(static_cast<uint16_t>((3 << 8) | needed));  // made by: Unix
    put_common(cd, 28);
    cd.u16(0);
    cd.u16(0);
    cd.u16(0);
    cd.u32(0100644u << 16);  // regular file, rw-r--r--
    cd.u32(z64 ? k32 : static_cast<uint32_t>(local));
    cd.bytes(e.name.data(), e.name.size());
    if (z64) {
      cd.u16(1);
      cd.u16(24);
      cd.u64(usize);
      cd.u64(csize);
      cd.u64(local);
    }
  }
  const uint64_t cd_off = out.b.size(), cd_size = cd.b.size(), count = entries.size();
  out.bytes(cd.b.data(), cd.b.size());
  const bool z64 = force_zip64 || count >= k16 || cd_off >= k32 || cd_size >= k32;
  if (z64) {
    const uint64_t z = out.b.size();
    out.u32(kZip64EndSig);
    out.u64(44);  // size of the rest of this record
    out.u16((3 << 8) | 45);
    out.u16(45);
    out.u32(0);
    out.u32(0);
    out.u64(count);
    out.u64(count);
    out.u64(cd_size);
    out.u64(cd_off);
    out.u32(kZip64LocatorSig);
    out.u32(0);
    out.u64(z);
    out.u32(1);
  }
  out.u32(kEndSig);
  out.u16(0);
  out.u16(0);
  out.u16(z64 ? k16 : static_cast<uint16_t>(count));
  out.u16(z64 ? k16 : static_cast<uint16_t>(count));
  out.u32(z64 ? k32 : static_cast<uint32_t>(cd_size));
  out.u32(z64 ? k32 : static_cast<uint32_t>(cd_off));
  out.u16(0);
  return std::move(out.b);
}

}  // namespace skirt::io
