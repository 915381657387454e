// ply_write.cpp: .ply writing (ascii or binary of either byte order) and the normal-to-colour mapping used
// by the SkiRT/POP exports.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/byte_order.hpp"
#include "io/ply.hpp"

namespace skirt::io {
namespace {

void append_float(std::string& s, float x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  s.append(buf, r.ptr);
}

template <class T>
void append_bin(std::string& s, T v, bool le) {
  unsigned char b[sizeof(T)];
  store_bytes<T>(b, v, le);
  s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

}  // namespace

void write_ply(const std::string& path, const PlyData& d, PlyFormat format) {
  const std::string who = "write_ply " + path + ": ";
  if (d.positions.size() % 3) fail(ErrorCode::kInvalidSize, who + "positions size is not a multiple of 3");
  const size_t n = d.positions.size() / 3;
  if (!d.normals.empty() && d.normals.size() != d.positions.size()) {
    fail(ErrorCode::kInvalidSize, who + "normals must be empty or as many as positions");
  }
  if (!d.colors.empty() && d.colors.size() != d.positions.size()) {
    fail(ErrorCode::kInvalidSize, who + "colors must be empty or 3 per point");
  }
  if (d.faces.size() % 3) fail(ErrorCode::kInvalidSize, who + "faces size is not a multiple of 3");
  for (size_t i = 0; i < d.faces.size(); ++i) {
    if (d.faces[i] < 0 || static_cast<size_t>(d.faces[i]) >= n) {
      fail(ErrorCode::kInvalidArgument, who + "faces[" + std::to_string(i) + "] = " + std::to_string(d.faces[i]) +
                                            " out of range (" + std::to_string(n) + " points)");
    }
  }
  const bool normals = !d.normals.empty(), colors = !d.colors.empty();
  const size_t nf = d.faces.size() / 3;

  std::string s = "ply\nformat ";
  s += format == PlyFormat::kAscii      ? "ascii"
       : format == PlyFormat::kBinaryLE ? "binary_little_endian"
                                        : "binary_big_endian";
  s += " 1.0\ncomment written by skirt\nelement vertex " + std::to_string(n) +
       "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) s += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) s += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (nf) s += "element face " + std::to_string(nf) + "\nproperty list uchar int vertex_indices\n";
  s += "end_header\n";

  if (format == PlyFormat::kAscii) {
    s.reserve(s.size() + n * (normals ? 70 : 36) + nf * 24);
    for (size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        if (k) s += ' ';
        append_float(s, d.positions[3 * i + k]);
      }
      for (int k = 0; normals && k < 3; ++k) {
        s += ' ';
        append_float(s, d.normals[3 * i + k]);
      }
      for (int k = 0; colors && k < 3; ++k) s += ' ' + std::to_string(d.colors[3 * i + k]);
      s += '\n';
    }
    for (size_t f = 0; f < nf; ++f) {
      s += "3 " + std::to_string(d.faces[3 * f]) + ' ' + std::to_string(d.faces[3 * f + 1]) + ' ' +
           std::to_string(d.faces[3 * f + 2]) + '\n';
    }
  } else {
    const bool le = format == PlyFormat::kBinaryLE;
    s.reserve(s.size() + n * (12 + (normals ? 12 : 0) + (colors ? 3 : 0)) + nf * 13);
    for (size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) append_bin<float>(s, d.positions[3 * i + k], le);
      for (int k = 0; normals && k < 3; ++k) append_bin<float>(s, d.normals[3 * i + k], le);
      for (int k = 0; colors && k < 3; ++k) s += static_cast<char>(d.colors[3 * i + k]);
    }
    for (size_t f = 0; f < nf; ++f) {
      s += static_cast<char>(3);
      for (int k = 0; k < 3; ++k) append_bin<int32_t>(s, d.faces[3 * f + k], le);
    }
  }
  write_file_atomic(path, s);
}

std::vector<unsigned char> normal_colors(const std::vector<float>& normals) {
  if (normals.size() % 3) fail(ErrorCode::kInvalidSize, "normal_colors: size is not a multiple of 3");
  std::vector<unsigned char> out(normals.size());
  for (size_t i = 0; i < normals.size(); ++i) {
    const float c = std::round((normals[i] * 0.5f + 0.5f) * 255.f);
    out[i] = static_cast<unsigned char>(std::isnan(c) ? 128.f : std::clamp(c, 0.f, 255.f));
  }
  return out;
}

}  // namespace skirt::io
