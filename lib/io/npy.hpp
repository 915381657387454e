// npy.hpp: NumPy .npy arrays and .npz archives on the host. NpyArray holds raw element bytes (always
// little-endian, whatever the file stored) plus dtype kind/size, shape and storage order; conversions
// return C-order values. Reads accept format versions 1-3, '<' '>' '|' byte orders, bool/int/uint/float
// dtypes and C or Fortran order; writes produce version 1.0 (2.0 for huge headers), little-endian.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace skirt::io {

struct NpyArray {
  char kind = 'f';                  // 'f' float, 'i' signed int, 'u' unsigned int, 'b' bool
  int itemsize = 4;                 // bytes per element: f 2/4/8, i/u 1/2/4/8, b 1
  std::vector<size_t> shape;        // empty = a scalar (one element)
  bool fortran_order = false;       // storage order of `data`
  std::vector<unsigned char> data;  // size() * itemsize bytes, little-endian elements

  // Number of elements (product of shape; 1 for a scalar).
  size_t size() const;
  // Values in C (row-major) order, converted from any kind. to_int64 throws kInvalidValue for a float
  // that is not a whole number or a uint64 above INT64_MAX.
  std::vector<float> to_float() const;
  std::vector<double> to_double() const;
  std::vector<int64_t> to_int64() const;
  std::vector<int32_t> to_int32() const;  // like to_int64, and throws kInvalidValue outside int32 range
  // The dtype as NumPy spells it, e.g. "<f4", "|u1".
  std::string descr() const;
};

// Builds C-order arrays; throws kInvalidSize when values.size() does not match the shape.
NpyArray make_npy(const std::vector<float>& values, const std::vector<size_t>& shape);
NpyArray make_npy(const std::vector<double>& values, const std::vector<size_t>& shape);
NpyArray make_npy(const std::vector<int32_t>& values, const std::vector<size_t>& shape);
NpyArray make_npy(const std::vector<int64_t>& values, const std::vector<size_t>& shape);
NpyArray make_npy(const std::vector<uint8_t>& values, const std::vector<size_t>& shape);

// The parsed header of one .npy blob. descr is the raw dtype text ("<f4", "|O", or a list for
// structured dtypes); data_offset is where element bytes begin.
struct NpyHeader {
  std::string descr;
  bool fortran_order = false;
  std::vector<size_t> shape;
  size_t data_offset = 0;
};
NpyHeader parse_npy_header(const unsigned char* bytes, size_t n, const std::string& where);

// True for object dtypes ('O': pickled Python objects), which this library never loads.
bool npy_is_object(const NpyHeader& header);
// True for bool/int/uint/float dtypes, the kinds NpyArray holds; false for objects, strings ('<U3', '|S3'),
// complex, datetime, void and structured dtypes.
bool npy_is_numeric(const NpyHeader& header);

// Parses a whole .npy blob; `where` names it in errors ("model.npz: entry 'f'"). Throws kFormat.
NpyArray parse_npy(const unsigned char* bytes, size_t n, const std::string& where);
// Serialises an array as a .npy blob (throws kInvalidArgument for a bad kind/itemsize/data size).
std::vector<unsigned char> serialize_npy(const NpyArray& array);

NpyArray read_npy(const std::string& path);
void write_npy(const std::string& path, const NpyArray& array);  // atomic (temp + rename)

// Reads every array of a .npz (a zip of .npy entries, stored or deflated). Keys drop the ".npy" suffix.
// Non-numeric arrays (objects/pickles such as SMPL-X's joint2num, strings such as bs_style) and entries that
// are not .npy files are skipped; their names go to *skipped if given.
std::map<std::string, NpyArray> read_npz(const std::string& path, std::vector<std::string>* skipped = nullptr);
// The same from the archive's bytes in memory; `where` names it in errors.
std::map<std::string, NpyArray> parse_npz(const unsigned char* bytes, size_t n, const std::string& where,
                                          std::vector<std::string>* skipped = nullptr);
// Writes arrays as `<key>.npy` entries, deflated when `compress` (np.savez_compressed) else stored
// (np.savez). Atomic.
void write_npz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool compress);

}  // namespace skirt::io
