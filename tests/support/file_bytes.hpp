// file_bytes.hpp: whole-file read and write for tests that damage files on purpose (header-only, so
// the C API tests, which link the public library only, can use it too).
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace skirt::test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

inline void spit(const std::filesystem::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

}  // namespace skirt::test
