// npy.cpp: the .npy format: header dictionary parsing, dtype handling, byte-order normalisation,
// C-order conversions (with Fortran transposition) and serialisation. The .npz archive layer is npz.cpp.
#include "io/npy.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/byte_order.hpp"

namespace skirt::io {
namespace {

const unsigned char kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};

// --- Header dictionary: {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), } -----------------

class DictParser {
 public:
  DictParser(const std::string& text, const std::string& where) : s_(text), where_(where) {}

  NpyHeader parse() {
    NpyHeader h;
    bool have_descr = false, have_order = false, have_shape = false;
    skip_ws();
    expect('{');
    for (;;) {
      skip_ws();
      if (peek() == '}') break;
      const std::string key = parse_string();
      skip_ws();
      expect(':');
      skip_ws();
      if (key == "descr") {
        h.descr = (peek() == '[') ? parse_bracketed() : parse_string();
        have_descr = true;
      } else if (key == "fortran_order") {
        h.fortran_order = parse_bool();
        have_order = true;
      } else if (key == "shape") {
        h.shape = parse_shape();
        have_shape = true;
      } else {
        bad("unexpected key '" + key + "'");
      }
      skip_ws();
      if (peek() == ',') {
        ++pos_;
      } else if (peek() != '}') {
        bad("expected ',' or '}'");
      }
    }
    if (!have_descr) bad("missing 'descr'");
    if (!have_order) bad("missing 'fortran_order'");
    if (!have_shape) bad("missing 'shape'");
    return h;
  }

 private:
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) ++pos_;
  }
  [[noreturn]] void bad(const std::string& what) const {
    fail(ErrorCode::kFormat,
         where_ + ": bad header: " + what + " at offset " + std::to_string(pos_) + " in \"" + s_.substr(0, 120) + "\"");
  }
  void expect(char c) {
    if (peek() != c) bad(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string parse_string() {
    const char q = peek();
    if (q != '\'' && q != '"') bad("expected a quoted string");
    const size_t end = s_.find(q, pos_ + 1);
    if (end == std::string::npos) bad("unterminated string");
    std::string out = s_.substr(pos_ + 1, end - pos_ - 1);
    pos_ = end + 1;
    return out;
  }
  // A structured dtype list, kept verbatim so the caller can name it in its error.
  std::string parse_bracketed() {
    int depth = 0;
    const size_t start = pos_;
    for (; pos_ < s_.size(); ++pos_) {
      if (s_[pos_] == '[') ++depth;
      if (s_[pos_] == ']' && --depth == 0) {
        ++pos_;
        return s_.substr(start, pos_ - start);
      }
    }
    bad("unterminated '['");
  }
  bool parse_bool() {
    if (s_.compare(pos_, 4, "True") == 0) {
      pos_ += 4;
      return true;
    }
    if (s_.compare(pos_, 5, "False") == 0) {
      pos_ += 5;
      return false;
    }
    bad("expected True or False");
  }
  std::vector<size_t> parse_shape() {
    std::vector<size_t> shape;
    expect('(');
    for (;;) {
      skip_ws();
      if (peek() == ')') break;
      if (peek() < '0' || peek() > '9') bad("expected a non-negative integer in shape");
      size_t v = 0;
      while (peek() >= '0' && peek() <= '9') {
        const size_t d = static_cast<size_t>(peek() - '0');
        if (v > (std::numeric_limits<size_t>::max() - d) / 10) bad("shape value too large");
        v = v * 10 + d;
        ++pos_;
      }
      if (peek() == 'L') ++pos_;  // Python 2 long suffix, as old NumPy wrote it
      shape.push_back(v);
      skip_ws();
      if (peek() == ',') {
        ++pos_;
      } else if (peek() != ')') {
        bad("expected ',' or ')' in shape");
      }
    }
    ++pos_;
    return shape;
  }

  const std::string& s_;
  const std::string& where_;
  size_t pos_ = 0;
};

struct Dtype {
  char kind;
  int itemsize;
  bool big_endian;
};

Dtype parse_descr(const std::string& descr, const std::string& where) {
  auto unsupported = [&]() -> Dtype {
    fail(ErrorCode::kFormat,
         where + ": dtype '" + descr + "' is not supported (only bool, int, uint and float arrays are)");
  };
  if (descr.size() < 2 || descr[0] == '[') return unsupported();
  const char order = descr[0];
  if (order != '<' && order != '>' && order != '|' && order != '=') return unsupported();
  const char k = descr[1];
  const std::string digits = descr.substr(2);
  int size = 0;
  if (k == '?' && digits.empty()) {
    size = 1;
  } else {
    if (digits.empty() || digits.size() > 2 || digits.find_first_not_of("0123456789") != std::string::npos) {
      return unsupported();
    }
    size = std::stoi(digits);
  }
  Dtype d{k == '?' ? 'b' : k, size, order == '>'};
  const bool ok = (d.kind == 'f' && (size == 2 || size == 4 || size == 8)) ||
                  ((d.kind == 'i' || d.kind == 'u') && (size == 1 || size == 2 || size == 4 || size == 8)) ||
                  (d.kind == 'b' && size == 1);
  if (!ok) return unsupported();
  if (order == '|' && size > 1) return unsupported();
  return d;
}

size_t element_count(const std::vector<size_t>& shape, const std::string& where) {
  size_t n = 1;
  for (size_t d : shape) {
    if (d != 0 && n > std::numeric_limits<size_t>::max() / d) fail(ErrorCode::kFormat, where + ": shape too large");
    n *= d;
  }
  return n;
}

std::string shape_text(const std::vector<size_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  if (shape.size() == 1) s += ",";
  return s + ")";
}

float half_to_float(uint16_t h) {
  const int sign = (h >> 15) & 1, exp = (h >> 10) & 0x1f, mant = h & 0x3ff;
  float v;
  if (exp == 0) {
    v = std::ldexp(static_cast<float>(mant), -24);
  } else if (exp == 31) {
    v = mant ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
  } else {
    v = std::ldexp(static_cast<float>(mant | 0x400), exp - 25);
  }
  return sign ? -v : v;
}

// Calls f(c_index, storage_index) for every element, in C order.
template <class F>
void for_each_c_order(const NpyArray& a, F f) {
  const size_t n = a.size();
  const size_t nd = a.shape.size();
  if (!a.fortran_order || nd < 2) {
    for (size_t i = 0; i < n; ++i) f(i, i);
    return;
  }
  if (n == 0) return;
  // Fortran strides (in elements): the first axis varies fastest in storage.
  std::vector<size_t> stride(nd), idx(nd, 0);
  stride[0] = 1;
  for (size_t k = 1; k < nd; ++k) stride[k] = stride[k - 1] * a.shape[k - 1];
  size_t off = 0;
  for (size_t i = 0; i < n; ++i) {
    f(i, off);
    // Advance the C-order odometer (last axis fastest), updating the storage offset incrementally.
    for (size_t k = nd; k-- > 0;) {
      if (++idx[k] < a.shape[k]) {
        off += stride[k];
        break;
      }
      off -= stride[k] * (a.shape[k] - 1);
      idx[k] = 0;
    }
  }
}

template <class Out>
std::vector<Out> convert_real(const NpyArray& a) {
  std::vector<Out> out(a.size());
  const unsigned char* p = a.data.data();
  auto run = [&](auto load) { for_each_c_order(a, [&](size_t i, size_t s) { out[i] = static_cast<Out>(load(s)); }); };
  const int sz = a.itemsize;
  switch (a.kind) {
    case 'f':
      if (sz == 2) run([p](size_t s) { return half_to_float(load_le<uint16_t>(p + 2 * s)); });
      if (sz == 4) run([p](size_t s) { return load_le<float>(p + 4 * s); });
      if (sz == 8) run([p](size_t s) { return load_le<double>(p + 8 * s); });
      break;
    case 'i':
      if (sz == 1) run([p](size_t s) { return load_le<int8_t>(p + s); });
      if (sz == 2) run([p](size_t s) { return load_le<int16_t>(p + 2 * s); });
      if (sz == 4) run([p](size_t s) { return load_le<int32_t>(p + 4 * s); });
      if (sz == 8) run([p](size_t s) { return load_le<int64_t>(p + 8 * s); });
      break;
    case 'u':
    case 'b':
      if (sz == 1) run([p](size_t s) { return load_le<uint8_t>(p + s); });
      if (sz == 2) run([p](size_t s) { return load_le<uint16_t>(p + 2 * s); });
      if (sz == 4) run([p](size_t s) { return load_le<uint32_t>(p + 4 * s); });
      if (sz == 8) run([p](size_t s) { return load_le<uint64_t>(p + 8 * s); });
      break;
  }
  return out;
}

void check_layout(const NpyArray& a) {
  const int sz = a.itemsize;
  const bool ok = (a.kind == 'f' && (sz == 2 || sz == 4 || sz == 8)) ||
                  ((a.kind == 'i' || a.kind == 'u') && (sz == 1 || sz == 2 || sz == 4 || sz == 8)) ||
                  (a.kind == 'b' && sz == 1);
  if (!ok) {
    fail(ErrorCode::kInvalidArgument,
         std::string("npy array: unsupported kind '") + a.kind + "' with itemsize " + std::to_string(sz));
  }
  if (a.data.size() != a.size() * static_cast<size_t>(a.itemsize)) {
    fail(ErrorCode::kInvalidArgument, "npy array: data holds " + std::to_string(a.data.size()) + " bytes but shape " +
                                          shape_text(a.shape) + " of " + a.descr() + " needs " +
                                          std::to_string(a.size() * a.itemsize));
  }
}

template <class T>
NpyArray make_array(const std::vector<T>& values, const std::vector<size_t>& shape, char kind) {
  NpyArray a;
  a.kind = kind;
  a.itemsize = static_cast<int>(sizeof(T));
  a.shape = shape;
  if (values.size() != a.size()) {
    fail(ErrorCode::kInvalidSize, "make_npy: " + std::to_string(values.size()) + " values do not fill shape " +
                                      shape_text(shape) + " (" + std::to_string(a.size()) + " elements)");
  }
  a.data.resize(values.size() * sizeof(T));
  for (size_t i = 0; i < values.size(); ++i) store_le<T>(a.data.data() + i * sizeof(T), values[i]);
  return a;
}

}  // namespace

size_t NpyArray::size() const {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

std::string NpyArray::descr() const {
  const char order = itemsize == 1 ? '|' : '<';
  return std::string(1, order) + kind + std::to_string(itemsize);
}

std::vector<float> NpyArray::to_float() const { return convert_real<float>(*this); }
std::vector<double> NpyArray::to_double() const { return convert_real<double>(*this); }

std::vector<int64_t> NpyArray::to_int64() const {
  if (kind == 'f') {
    std::vector<double> d = to_double();
    std::vector<int64_t> out(d.size());
    for (size_t i = 0; i < d.size(); ++i) {
      // 2^63 is exactly representable; anything at or above it does not fit.
      if (!(d[i] == std::floor(d[i])) || d[i] < -9223372036854775808.0 || d[i] >= 9223372036854775808.0) {
        fail(ErrorCode::kInvalidValue, "npy " + descr() + " array: element " + std::to_string(i) + " (" +
                                           std::to_string(d[i]) + ") is not a whole number in int64 range");
      }
      out[i] = static_cast<int64_t>(d[i]);
    }
    return out;
  }
  if (kind == 'u' && itemsize == 8) {
    std::vector<uint64_t> u = convert_real<uint64_t>(*this);
    std::vector<int64_t> out(u.size());
    for (size_t i = 0; i < u.size(); ++i) {
      if (u[i] > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
        fail(ErrorCode::kInvalidValue,
             "npy <u8 array: element " + std::to_string(i) + " (" + std::to_string(u[i]) + ") exceeds int64 range");
      }
      out[i] = static_cast<int64_t>(u[i]);
    }
    return out;
  }
  return convert_real<int64_t>(*this);
}

std::vector<int32_t> NpyArray::to_int32() const {
  std::vector<int64_t> w = to_int64();
  std::vector<int32_t> out(w.size());
  for (size_t i = 0; i < w.size(); ++i) {
    if (w[i] < std::numeric_limits<int32_t>::min() || w[i] > std::numeric_limits<int32_t>::max()) {
      fail(ErrorCode::kInvalidValue, "npy " + descr() + " array: element " + std::to_string(i) + " (" +
                                         std::to_string(w[i]) + ") exceeds int32 range");
    }
    out[i] = static_cast<int32_t>(w[i]);
  }
  return out;
}

NpyArray make_npy(const std::vector<float>& v, const std::vector<size_t>& s) { return make_array(v, s, 'f'); }
NpyArray make_npy(const std::vector<double>& v, const std::vector<size_t>& s) { return make_array(v, s, 'f'); }
NpyArray make_npy(const std::vector<int32_t>& v, const std::vector<size_t>& s) { return make_array(v, s, 'i'); }
NpyArray make_npy(const std::vector<int64_t>& v, const std::vector<size_t>& s) { return make_array(v, s, 'i'); }
NpyArray make_npy(const std::vector<uint8_t>& v, const std::vector<size_t>& s) { return make_array(v, s, 'u'); }

NpyHeader parse_npy_header(const unsigned char* bytes, size_t n, const std::string& where) {
  if (n < 10 || std::memcmp(bytes, kMagic, 6) != 0) {
    fail(ErrorCode::kFormat, where + ": not a .npy file (bad magic, expected \\x93NUMPY)");
  }
  const int major = bytes[6];
  size_t header_len = 0, prefix = 0;
  if (major == 1) {
    header_len = load_le<uint16_t>(bytes + 8);
    prefix = 10;
  } else if (major == 2 || major == 3) {
    if (n < 12) fail(ErrorCode::kFormat, where + ": truncated .npy header");
    header_len = load_le<uint32_t>(bytes + 8);
    prefix = 12;
  } else {
    fail(ErrorCode::kFormat,
         where + ": unsupported .npy format version " + std::to_string(major) + "." + std::to_string(bytes[7]));
  }
  if (header_len > n - prefix) {
    fail(ErrorCode::kFormat, where + ": truncated .npy header (declares " + std::to_string(header_len) +
                                 " bytes, file has " + std::to_string(n - prefix) + ")");
  }
  const std::string text(reinterpret_cast<const char*>(bytes + prefix), header_len);
  NpyHeader h = DictParser(text, where).parse();
  h.data_offset = prefix + header_len;
  return h;
}

bool npy_is_object(const NpyHeader& header) { return header.descr.size() >= 2 && header.descr[1] == 'O'; }

bool npy_is_numeric(const NpyHeader& header) {
  const std::string& d = header.descr;
  return d.size() >= 2 && std::string("<>|=").find(d[0]) != std::string::npos &&
         std::string("fiub?").find(d[1]) != std::string::npos;
}

NpyArray parse_npy(const unsigned char* bytes, size_t n, const std::string& where) {
  const NpyHeader h = parse_npy_header(bytes, n, where);
  if (npy_is_object(h)) {
    fail(ErrorCode::kFormat, where + ": object array (dtype '" + h.descr + "', pickled Python objects) cannot be read");
  }
  const Dtype d = parse_descr(h.descr, where);
  NpyArray a;
  a.kind = d.kind;
  a.itemsize = d.itemsize;
  a.shape = h.shape;
  a.fortran_order = h.fortran_order;
  const size_t count = element_count(h.shape, where);
  const size_t have = n - h.data_offset;
  if (count > std::numeric_limits<size_t>::max() / d.itemsize || count * d.itemsize != have) {
    fail(ErrorCode::kFormat, where + ": data holds " + std::to_string(have) + " bytes but shape " +
                                 shape_text(h.shape) + " of '" + h.descr + "' needs " +
                                 std::to_string(count * d.itemsize) +
                                 (have < count * d.itemsize ? " (truncated)" : ""));
  }
  a.data.assign(bytes + h.data_offset, bytes + n);
  if (d.big_endian && d.itemsize > 1) {
    for (size_t i = 0; i < count; ++i) {
      unsigned char* e = a.data.data() + i * d.itemsize;
      for (int lo = 0, hi = d.itemsize - 1; lo < hi; ++lo, --hi) std::swap(e[lo], e[hi]);
    }
  }
  return a;
}

std::vector<unsigned char> serialize_npy(const NpyArray& a) {
  check_layout(a);
  std::string dict = "{'descr': '" + a.descr() + "', 'fortran_order': " + (a.fortran_order ? "True" : "False") +
                     ", 'shape': " + shape_text(a.shape) + ", }";
  // Pad with spaces so magic + length field + dict + '\n' is a multiple of 64, as NumPy does.
  size_t prefix = 10;
  size_t total = prefix + dict.size() + 1;
  if (total - prefix > 65535) {
    prefix = 12;
    total = prefix + dict.size() + 1;
  }
  dict.append((64 - total % 64) % 64, ' ');
  dict += '\n';
  std::vector<unsigned char> out(prefix + dict.size() + a.data.size());
  std::memcpy(out.data(), kMagic, 6);
  out[6] = prefix == 10 ? 1 : 2;
  out[7] = 0;
  if (prefix == 10) {
    store_le<uint16_t>(out.data() + 8, static_cast<uint16_t>(dict.size()));
  } else {
    store_le<uint32_t>(out.data() + 8, static_cast<uint32_t>(dict.size()));
  }
  std::memcpy(out.data() + prefix, dict.data(), dict.size());
  if (!a.data.empty()) std::memcpy(out.data() + prefix + dict.size(), a.data.data(), a.data.size());
  return out;
}

NpyArray read_npy(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  return parse_npy(bytes.data(), bytes.size(), path);
}

void write_npy(const std::string& path, const NpyArray& array) {
  const std::vector<unsigned char> bytes = serialize_npy(array);
  write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace skirt::io
