// ply_read.cpp: .ply parsing: the header (elements, scalar and list properties), then the body in ascii
// (one element per line, errors naming the line) or binary of either byte order (errors naming the element).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/byte_order.hpp"
#include "io/ply.hpp"
#include "io/text_parse.hpp"

namespace skirt::io {
namespace {

enum class PType { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

int type_size(PType t) {
  switch (t) {
    case PType::kI8:
    case PType::kU8:
      return 1;
    case PType::kI16:
    case PType::kU16:
      return 2;
    case PType::kI32:
    case PType::kU32:
    case PType::kF32:
      return 4;
    case PType::kF64:
      return 8;
  }
  return 0;
}

bool is_float(PType t) { return t == PType::kF32 || t == PType::kF64; }

bool parse_type(std::string_view s, PType& t) {
  struct Name {
    const char* a;
    const char* b;
    PType t;
  };
  static const Name names[] = {{"char", "int8", PType::kI8},      {"uchar", "uint8", PType::kU8},
                               {"short", "int16", PType::kI16},   {"ushort", "uint16", PType::kU16},
                               {"int", "int32", PType::kI32},     {"uint", "uint32", PType::kU32},
                               {"float", "float32", PType::kF32}, {"double", "float64", PType::kF64}};
  for (const Name& n : names) {
    if (s == n.a || s == n.b) {
      t = n.t;
      return true;
    }
  }
  return false;
}

// Where a vertex property's value goes.
enum Slot { kNone = -1, kX, kY, kZ, kNx, kNy, kNz, kR, kG, kB, kNumSlots };

Slot slot_of(std::string_view name) {
  static const std::pair<const char*, Slot> table[] = {
      {"x", kX},   {"y", kY},   {"z", kZ},           {"nx", kNx},           {"ny", kNy},
      {"nz", kNz}, {"red", kR}, {"green", kG},       {"blue", kB},          {"r", kR},
      {"g", kG},   {"b", kB},   {"diffuse_red", kR}, {"diffuse_green", kG}, {"diffuse_blue", kB}};
  for (const auto& [n, s] : table) {
    if (name == n) return s;
  }
  return kNone;
}

struct Prop {
  std::string name;
  bool list = false;
  PType count_type = PType::kU8;
  PType type = PType::kF32;
  int slot = kNone;      // vertex element only
  bool indices = false;  // the face element's index list
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Prop> props;
  bool scalars_only() const {
    return std::none_of(props.begin(), props.end(), [](const Prop& p) { return p.list; });
  }
};

struct Header {
  enum Format { kAscii, kLE, kBE } format = kAscii;
  char eol = '\n';  // line end of the header (and ascii body): '\n' (LF or CRLF) or '\r' (lone CR)
  std::vector<Element> elements;
  size_t data_offset = 0;
  int lines = 0;  // header line count (ascii body line numbers continue from here)
};

// PLY allows LF, CRLF and lone CR line ends; the magic line's end sets the convention (a binary body may
// begin with a 0x0A byte, so a lone-CR header cannot be read by splitting at LF).
char detect_eol(std::string_view text) {
  const size_t at = text.find_first_of("\r\n");
  if (at == std::string_view::npos || text[at] == '\n') return '\n';
  return at + 1 < text.size() && text[at + 1] == '\n' ? '\n' : '\r';
}

Header parse_header(const unsigned char* bytes, size_t n, const std::string& where) {
  const std::string_view text(reinterpret_cast<const char*>(bytes), n);
  Header h;
  h.eol = detect_eol(text);
  LineReader lines(text, h.eol);
  std::string_view line;
  std::vector<std::string_view> tok;
  auto bad = [&](const std::string& what) -> void {
    fail(ErrorCode::kFormat, where + " line " + std::to_string(lines.number()) + ": " + what);
  };
  if (!lines.next(line)) fail(ErrorCode::kFormat, where + ": empty file, not a PLY file");
  split_blanks(line, tok);
  if (tok.size() != 1 || tok[0] != "ply")
    fail(ErrorCode::kFormat, where + ": not a PLY file (bad magic, expected 'ply')");
  bool have_format = false;
  for (;;) {
    if (!lines.next(line)) fail(ErrorCode::kFormat, where + ": header has no end_header line (truncated?)");
    split_blanks(line, tok);
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (tok.size() != 3) bad("format line needs 'format <type> <version>'");
      if (tok[1] == "ascii") {
        h.format = Header::kAscii;
      } else if (tok[1] == "binary_little_endian") {
        h.format = Header::kLE;
      } else if (tok[1] == "binary_big_endian") {
        h.format = Header::kBE;
      } else {
        bad("unknown format '" + std::string(tok[1]) + "'");
      }
      if (tok[2] != "1.0") bad("unsupported PLY version '" + std::string(tok[2]) + "'");
      have_format = true;
    } else if (key == "element") {
      Element e;
      if (tok.size() != 3 || !parse_number(tok[2], e.count)) bad("element line needs 'element <name> <count>'");
      e.name = std::string(tok[1]);
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) bad("property before any element");
      Prop p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.list = true;
        if (!parse_type(tok[2], p.count_type)) bad("unknown list count type '" + std::string(tok[2]) + "'");
        if (is_float(p.count_type)) bad("list count type must be an integer type");
        if (!parse_type(tok[3], p.type)) bad("unknown list item type '" + std::string(tok[3]) + "'");
        p.name = std::string(tok[4]);
      } else if (tok.size() == 3 && tok[1] != "list") {
        if (!parse_type(tok[1], p.type)) bad("unknown property type '" + std::string(tok[1]) + "'");
        p.name = std::string(tok[2]);
      } else {
        bad("property line needs 'property <type> <name>' or 'property list <count type> <type> <name>'");
      }
      h.elements.back().props.push_back(std::move(p));
    }
    // Other lines are tolerated: Blender 2.47 wrote a bare "Created by ..." line into the header.
  }
  if (!have_format) fail(ErrorCode::kFormat, where + ": header has no format line");
  h.data_offset = lines.offset() > n ? n : lines.offset();
  h.lines = lines.number();
  return h;
}

// Wires properties to their destinations; returns the vertex element index. A file without a 'vertex'
// element is refused with the elements it has (points stored under another name would otherwise be
// read silently as an empty cloud).
int wire(Header& h, const std::string& where) {
  int vertex = -1;
  for (size_t i = 0; i < h.elements.size(); ++i) {
    Element& e = h.elements[i];
    if (e.name == "vertex" && vertex < 0) {
      vertex = static_cast<int>(i);
      for (Prop& p : e.props) {
        if (!p.list) p.slot = slot_of(p.name);
      }
    } else if (e.name == "face") {
      Prop* idx = nullptr;
      int lists = 0;
      for (Prop& p : e.props) {
        if (!p.list) continue;
        ++lists;
        if (p.name == "vertex_indices" || p.name == "vertex_index") idx = &p;
      }
      if (!idx && lists == 1) {
        idx = &*std::find_if(e.props.begin(), e.props.end(), [](const Prop& p) { return p.list; });
      }
      if (idx) {
        if (is_float(idx->type)) fail(ErrorCode::kFormat, where + ": face list '" + idx->name + "' has a float type");
        idx->indices = true;
      }
    }
  }
  if (vertex < 0) {
    std::string found;
    for (const Element& e : h.elements)
      found += (found.empty() ? "" : ", ") + ("'" + e.name + "' (" + std::to_string(e.count) + ")");
    fail(ErrorCode::kFormat,
         where + ": no 'vertex' element (points are read from the element named 'vertex'; " +
             (found.empty() ? std::string("the header declares no elements") : "the header declares " + found) + ")");
  }
  int have[kNumSlots] = {};
  for (const Prop& p : h.elements[vertex].props) {
    if (p.slot >= 0) have[p.slot] = 1;
  }
  if (!have[kX] || !have[kY] || !have[kZ]) fail(ErrorCode::kFormat, where + ": vertex element lacks x, y or z");
  return vertex;
}

// Collects one element's values into PlyData.
class Sink {
 public:
  Sink(PlyData& out, const Element& e, bool is_vertex) : out_(out), vertex_(is_vertex) {
    if (!vertex_) return;
    for (const Prop& p : e.props) {
      if (p.slot >= 0) have_[p.slot] = true;
      if (p.slot >= kR && p.slot <= kB) color_float_ = color_float_ || is_float(p.type);
    }
    normals_ = have_[kNx] && have_[kNy] && have_[kNz];
    colors_ = have_[kR] && have_[kG] && have_[kB];
  }
  void begin() { std::fill(std::begin(vals_), std::end(vals_), 0.0); }
  void scalar(const Prop& p, double v) {
    if (p.slot >= 0) vals_[p.slot] = v;
  }
  void end() {
    if (!vertex_) return;
    for (int k = kX; k <= kZ; ++k) out_.positions.push_back(static_cast<float>(vals_[k]));
    if (normals_) {
      for (int k = kNx; k <= kNz; ++k) out_.normals.push_back(static_cast<float>(vals_[k]));
    }
    if (colors_) {
      for (int k = kR; k <= kB; ++k) {
        const double c = color_float_ ? vals_[k] * 255.0 : vals_[k];
        out_.colors.push_back(static_cast<unsigned char>(std::clamp(std::lround(c), 0L, 255L)));
      }
    }
  }
  void reserve(size_t n) {
    if (!vertex_) return;
    out_.positions.reserve(3 * n);
    if (normals_) out_.normals.reserve(3 * n);
    if (colors_) out_.colors.reserve(3 * n);
  }

 private:
  PlyData& out_;
  bool vertex_;
  bool have_[kNumSlots] = {};
  bool normals_ = false, colors_ = false, color_float_ = false;
  double vals_[kNumSlots];
};

// Fan-triangulates one polygon into out.faces, checking the indices are non-negative.
// `nv` is the vertex count when the vertex element came first, else INT32_MAX (checked after reading).
void add_polygon(PlyData& out, const std::vector<long long>& poly, long long nv, const std::string& at) {
  for (long long i : poly) {
    if (i < 0 || i >= nv) {
      fail(ErrorCode::kFormat, at + ": vertex index " + std::to_string(i) + " out of range" +
                                   (nv < INT32_MAX ? " (" + std::to_string(nv) + " vertices)" : ""));
    }
  }
  for (size_t k = 1; k + 1 < poly.size(); ++k) {
    out.faces.push_back(static_cast<int>(poly[0]));
    out.faces.push_back(static_cast<int>(poly[k]));
    out.faces.push_back(static_cast<int>(poly[k + 1]));
  }
}

long long vertex_limit(const Header& h, int vertex, size_t element) {
  const size_t nv = h.elements[vertex].count;
  return static_cast<size_t>(vertex) < element && nv < INT32_MAX ? static_cast<long long>(nv) : INT32_MAX;
}

double load_value(const unsigned char* p, PType t, bool le) {
  switch (t) {
    case PType::kI8:
      return static_cast<int8_t>(*p);
    case PType::kU8:
      return *p;
    case PType::kI16:
      return load_bytes<int16_t>(p, le);
    case PType::kU16:
      return load_bytes<uint16_t>(p, le);
    case PType::kI32:
      return load_bytes<int32_t>(p, le);
    case PType::kU32:
      return load_bytes<uint32_t>(p, le);
    case PType::kF32:
      return load_bytes<float>(p, le);
    case PType::kF64:
      return load_bytes<double>(p, le);
  }
  return 0;
}

void read_binary(const unsigned char* bytes, size_t n, const Header& h, int vertex, PlyData& out,
                 const std::string& where) {
  const bool le = h.format == Header::kLE;
  size_t pos = h.data_offset;
  std::vector<long long> poly;
  for (size_t ei = 0; ei < h.elements.size(); ++ei) {
    const Element& e = h.elements[ei];
    Sink sink(out, e, static_cast<int>(ei) == vertex);
    size_t min_record = 0;
    for (const Prop& p : e.props) min_record += type_size(p.list ? p.count_type : p.type);
    if (min_record > 0 && e.count <= (n - pos) / min_record) sink.reserve(e.count);
    // An element without properties occupies no bytes: skip it rather than loop over its count (not the
    // vertex element, which has x, y and z). Every other record consumes at least one byte.
    if (e.props.empty()) continue;
    for (size_t i = 0; i < e.count; ++i) {
      auto need = [&](size_t k) {
        if (k > n - pos) {
          fail(ErrorCode::kFormat, where + ": " + e.name + " " + std::to_string(i) + ": file ends early (binary)");
        }
      };
      sink.begin();
      for (const Prop& p : e.props) {
        if (!p.list) {
          need(type_size(p.type));
          sink.scalar(p, load_value(bytes + pos, p.type, le));
          pos += type_size(p.type);
          continue;
        }
        need(type_size(p.count_type));
        const double cnt = load_value(bytes + pos, p.count_type, le);
        pos += type_size(p.count_type);
        if (cnt < 0) {
          fail(ErrorCode::kFormat, where + ": " + e.name + " " + std::to_string(i) + ": negative list length");
        }
        const size_t count = static_cast<size_t>(cnt), isz = type_size(p.type);
        if (count > (n - pos) / isz) need(SIZE_MAX);
        if (p.indices) {
          poly.resize(count);
          for (size_t k = 0; k < count; ++k)
            poly[k] = static_cast<long long>(load_value(bytes + pos + k * isz, p.type, le));
          add_polygon(out, poly, vertex_limit(h, vertex, ei), where + ": " + e.name + " " + std::to_string(i));
        }
        pos += count * isz;
      }
      sink.end();
    }
  }
}

void read_ascii(const unsigned char* bytes, size_t n, const Header& h, int vertex, PlyData& out,
                const std::string& where) {
  const std::string_view text(reinterpret_cast<const char*>(bytes) + h.data_offset, n - h.data_offset);
  LineReader lines(text, h.eol);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<long long> poly;
  auto at_line = [&]() { return where + " line " + std::to_string(h.lines + lines.number()); };
  for (size_t ei = 0; ei < h.elements.size(); ++ei) {
    const Element& e = h.elements[ei];
    Sink sink(out, e, static_cast<int>(ei) == vertex);
    if (e.count <= text.size() / 2) sink.reserve(e.count);
    const bool flat = e.scalars_only();
    for (size_t i = 0; i < e.count; ++i) {
      do {
        if (!lines.next(line)) {
          fail(ErrorCode::kFormat, where + ": element '" + e.name + "' declares " + std::to_string(e.count) +
                                       " entries, file ends after " + std::to_string(i) + " (ascii)");
        }
        split_blanks(line, tok);
      } while (tok.empty());
      if (flat && tok.size() != e.props.size()) {
        fail(ErrorCode::kFormat, at_line() + ": expected " + std::to_string(e.props.size()) + " properties, found " +
                                     std::to_string(tok.size()));
      }
      size_t t = 0;
      sink.begin();
      for (size_t pi = 0; pi < e.props.size(); ++pi) {
        const Prop& p = e.props[pi];
        auto number = [&](PType type, const char* what) -> double {
          if (t >= tok.size()) {
            fail(ErrorCode::kFormat, at_line() + ": " + e.name + " " + std::to_string(i) + ": line ends before " +
                                         what + " '" + p.name + "'");
          }
          const std::string_view s = tok[t++];
          double d;
          long long q;
          if (is_float(type) ? parse_number(s, d) : (parse_number(s, q) && ((d = static_cast<double>(q)), true))) {
            return d;
          }
          fail(ErrorCode::kFormat, at_line() + ": property '" + p.name + "': '" + std::string(s) + "' is not " +
                                       (is_float(type) ? "a number" : "an integer"));
        };
        if (!p.list) {
          sink.scalar(p, number(p.type, "property"));
          continue;
        }
        // A list missing at the end of the line reads as empty (Blender 2.77 wrote such vertex lines).
        if (t == tok.size() && std::all_of(e.props.begin() + pi, e.props.end(), [](const Prop& q) { return q.list; })) {
          break;
        }
        const double cnt = number(p.count_type, "the count of list");
        if (cnt < 0) fail(ErrorCode::kFormat, at_line() + ": list '" + p.name + "' has a negative length");
        const size_t count = static_cast<size_t>(cnt);
        if (count > tok.size() - t) {
          fail(ErrorCode::kFormat, at_line() + ": list '" + p.name + "' declares " + std::to_string(count) +
                                       " values, found " + std::to_string(tok.size() - t));
        }
        poly.resize(count);
        for (size_t k = 0; k < count; ++k) poly[k] = static_cast<long long>(number(p.type, "list"));
        if (p.indices) add_polygon(out, poly, vertex_limit(h, vertex, ei), at_line());
      }
      if (t != tok.size()) {
        fail(ErrorCode::kFormat, at_line() + ": " + std::to_string(tok.size() - t) + " extra values after element '" +
                                     e.name + "' " + std::to_string(i));
      }
      sink.end();
    }
  }
  while (lines.next(line)) {
    split_blanks(line, tok);
    if (!tok.empty()) fail(ErrorCode::kFormat, at_line() + ": data after the last declared element");
  }
}

}  // namespace

PlyData parse_ply(const unsigned char* bytes, size_t n, const std::string& where) {
  Header h = parse_header(bytes, n, where);
  const int vertex = wire(h, where);
  PlyData out;
  int have[kNumSlots] = {};
  for (const Prop& p : h.elements[vertex].props)
    if (p.slot >= 0) have[p.slot] = 1;
  out.has_normals = have[kNx] && have[kNy] && have[kNz];
  out.has_colors = have[kR] && have[kG] && have[kB];
  if (h.format == Header::kAscii) {
    read_ascii(bytes, n, h, vertex, out, where);
  } else {
    read_binary(bytes, n, h, vertex, out, where);
  }
  const size_t nv = out.positions.size() / 3;
  for (size_t i = 0; i < out.faces.size(); ++i) {
    if (static_cast<size_t>(out.faces[i]) >= nv) {
      fail(ErrorCode::kFormat, where + ": face " + std::to_string(i / 3) + " (triangulated): vertex index " +
                                   std::to_string(out.faces[i]) + " out of range (" + std::to_string(nv) +
                                   " vertices)");
    }
  }
  return out;
}

PlyData read_ply(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  return parse_ply(bytes.data(), bytes.size(), path);
}

}  // namespace skirt::io
