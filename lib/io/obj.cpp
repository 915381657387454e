// obj.cpp: line-oriented .obj parsing (v/vt/vn/f, fan triangulation, relative indices, '\' line
// continuation) and writing.
#include "io/obj.hpp"

#include <algorithm>
#include <string_view>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/text_parse.hpp"

namespace skirt::io {
namespace {

struct Corner {
  long v, t, n;  // resolved 0-based indices; -1 = absent
};

class ObjParser {
 public:
  explicit ObjParser(const std::string& where) : where_(where) {}

  ObjMesh run(std::string_view text) {
    LineReader lines(text);
    std::string_view raw;
    std::string joined;
    std::vector<std::string_view> tok;
    while (lines.next(raw)) {
      line_ = lines.number();
      std::string_view line = raw;
      // A trailing backslash continues the record on the next line.
      if (!line.empty() &&
          (line.back() == '\\' || (line.size() > 1 && line.back() == '\r' && line[line.size() - 2] == '\\'))) {
        joined.clear();
        std::string_view part = raw;
        for (;;) {
          while (!part.empty() && (part.back() == '\r')) part.remove_suffix(1);
          if (part.empty() || part.back() != '\\') {
            joined.append(part);
            break;
          }
          joined.append(part.substr(0, part.size() - 1)).push_back(' ');
          if (!lines.next(part)) break;
        }
        line = joined;
      }
      const size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      split_blanks(line, tok);
      if (tok.empty()) continue;
      const std::string_view key = tok[0];
      if (key == "v") {
        read_floats(tok, 3, mesh_.v, "v");
      } else if (key == "vt") {
        read_floats(tok, tok.size() >= 3 ? 2 : 1, mesh_.vt, "vt");
        if (tok.size() == 2) mesh_.vt.push_back(0.f);  // 1-D texture coordinate: v = 0
      } else if (key == "vn") {
        read_floats(tok, 3, mesh_.vn, "vn");
      } else if (key == "f") {
        read_face(tok);
      }
      // Anything else (o, g, s, usemtl, mtllib, l, p, vp, ...) carries nothing this library uses.
    }
    finish();
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void bad(const std::string& what) const {
    fail(ErrorCode::kFormat, where_ + " line " + std::to_string(line_) + ": " + what);
  }

  void read_floats(const std::vector<std::string_view>& tok, size_t need, std::vector<float>& out, const char* key) {
    if (tok.size() < need + 1) {
      bad(std::string("'") + key + "' needs " + std::to_string(need) + " numbers, found " +
          std::to_string(tok.size() - 1));
    }
    // Extra fields (w, or vertex colours after v) are checked as numbers, then dropped.
    for (size_t i = 1; i < tok.size(); ++i) {
      float x;
      if (!parse_number(tok[i], x)) {
        bad(std::string("field ") + std::to_string(i) + " of '" + key + "': '" + std::string(tok[i]) +
            "' is not a number");
      }
      if (i <= need) out.push_back(x);
    }
  }

  long resolve(std::string_view s, size_t count, const char* what) const {
    long i;
    if (!parse_number(s, i)) bad(std::string("bad ") + what + " index '" + std::string(s) + "'");
    if (i == 0) bad(std::string(what) + " index 0 (OBJ indices start at 1)");
    if (i < 0) {
      if (static_cast<size_t>(-i) > count) {
        bad(std::string("relative ") + what + " index " + std::to_string(i) + " reaches before the first of " +
            std::to_string(count) + " defined so far");
      }
      return static_cast<long>(count) + i;
    }
    return i - 1;  // positive indices are range-checked once the whole file is read
  }

  void read_face(const std::vector<std::string_view>& tok) {
    if (tok.size() < 4) bad("face needs at least 3 corners, found " + std::to_string(tok.size() - 1));
    corners_.clear();
    for (size_t k = 1; k < tok.size(); ++k) {
      std::string_view c = tok[k];
      const size_t s1 = c.find('/');
      const size_t s2 = s1 == std::string_view::npos ? s1 : c.find('/', s1 + 1);
      Corner q{resolve(c.substr(0, s1), mesh_.v.size() / 3, "vertex"), -1, -1};
      if (s1 != std::string_view::npos) {
        std::string_view t = c.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
        if (!t.empty()) q.t = resolve(t, mesh_.vt.size() / 2, "texture");
        if (s2 != std::string_view::npos) {
          std::string_view n = c.substr(s2 + 1);
          if (n.empty() || n.find('/') != std::string_view::npos) bad("bad face corner '" + std::string(c) + "'");
          q.n = resolve(n, mesh_.vn.size() / 3, "normal");
        }
      }
      corners_.push_back(q);
    }
    for (size_t k = 1; k + 1 < corners_.size(); ++k) {
      for (const Corner* q : {&corners_[0], &corners_[k], &corners_[k + 1]}) {
        mesh_.f.push_back(static_cast<int>(q->v));
        mesh_.ft.push_back(static_cast<int>(q->t));
        mesh_.fn.push_back(static_cast<int>(q->n));
        lines_.push_back(line_);
      }
    }
  }

  // -1 marks a corner without this index; -2 or below never comes out of resolve().
  void check_range(const std::vector<int>& idx, size_t count, const char* what) {
    for (size_t i = 0; i < idx.size(); ++i) {
      if (idx[i] != -1 && (idx[i] < 0 || static_cast<size_t>(idx[i]) >= count)) {
        line_ = lines_[i];
        bad(std::string(what) + " index " + std::to_string(idx[i] + 1) + " out of range (" + std::to_string(count) +
            " defined)");
      }
    }
  }

  void finish() {
    // Index lists no corner uses are dropped, so plain meshes get empty ft/fn.
    auto all_absent = [](const std::vector<int>& a) {
      return std::all_of(a.begin(), a.end(), [](int i) { return i == -1; });
    };
    if (all_absent(mesh_.ft)) mesh_.ft.clear();
    if (all_absent(mesh_.fn)) mesh_.fn.clear();
    check_range(mesh_.f, mesh_.v.size() / 3, "vertex");
    check_range(mesh_.ft, mesh_.vt.size() / 2, "texture");
    check_range(mesh_.fn, mesh_.vn.size() / 3, "normal");
  }

  const std::string& where_;
  ObjMesh mesh_;
  std::vector<Corner> corners_;
  std::vector<int> lines_;  // source line of every emitted triangle corner, for late range errors
  int line_ = 0;
};

void append_float(std::string& s, float x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  s.append(buf, r.ptr);
}

void check_indices(const std::vector<int>& idx, size_t count, const char* name, bool allow_absent) {
  for (size_t i = 0; i < idx.size(); ++i) {
    if ((idx[i] < 0 && !(allow_absent && idx[i] == -1)) || (idx[i] >= 0 && static_cast<size_t>(idx[i]) >= count)) {
      fail(ErrorCode::kInvalidArgument, std::string("write_obj: ") + name + "[" + std::to_string(i) + "] = " +
                                            std::to_string(idx[i]) + " out of range (" + std::to_string(count) + ")");
    }
  }
}

}  // namespace

ObjMesh parse_obj(const std::string& text, const std::string& where) { return ObjParser(where).run(text); }

ObjMesh read_obj(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  return parse_obj(std::string(bytes.begin(), bytes.end()), path);
}

void write_obj(const std::string& path, const ObjMesh& m) {
  auto size_err = [&](const std::string& what) { fail(ErrorCode::kInvalidSize, "write_obj " + path + ": " + what); };
  if (m.v.size() % 3 || m.vn.size() % 3 || m.vt.size() % 2 || m.f.size() % 3) {
    size_err("v/vn sizes must be multiples of 3, vt of 2, f of 3");
  }
  if (!m.ft.empty() && m.ft.size() != m.f.size()) size_err("ft must be empty or as long as f");
  if (!m.fn.empty() && m.fn.size() != m.f.size()) size_err("fn must be empty or as long as f");
  check_indices(m.f, m.v.size() / 3, "f", false);
  check_indices(m.ft, m.vt.size() / 2, "ft", true);
  check_indices(m.fn, m.vn.size() / 3, "fn", true);
  std::string s = "# written by skirt\n";
  s.reserve(m.v.size() * 12 + m.f.size() * 10);
  auto records = [&](const char* key, const std::vector<float>& a, size_t dim) {
    for (size_t i = 0; i < a.size(); i += dim) {
      s += key;
      for (size_t k = 0; k < dim; ++k) {
        s += ' ';
        append_float(s, a[i + k]);
      }
      s += '\n';
    }
  };
  records("v", m.v, 3);
  records("vt", m.vt, 2);
  records("vn", m.vn, 3);
  for (size_t i = 0; i < m.f.size(); i += 3) {
    s += 'f';
    for (size_t k = i; k < i + 3; ++k) {
      s += ' ';
      const int t = m.ft.empty() ? -1 : m.ft[k], n = m.fn.empty() ? -1 : m.fn[k];
      s += std::to_string(m.f[k] + 1);
      if (t >= 0 || n >= 0) s += '/';
      if (t >= 0) s += std::to_string(t + 1);
      if (n >= 0) s += '/' + std::to_string(n + 1);
    }
    s += '\n';
  }
  write_file_atomic(path, s);
}

}  // namespace skirt::io
