// embedded_kernels.cpp: lookup of embedded kernel sources, with the SKIRT_KERNEL_DIR developer override.
#include "runtime/embedded_kernels.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "runtime/error.hpp"

namespace skirt {

std::string kernel_source(const std::string& name) {
  if (const char* dir = std::getenv("SKIRT_KERNEL_DIR"); dir && *dir) {
    const std::string path = std::string(dir) + "/" + name + ".cl";
    std::ifstream f(path, std::ios::binary);
    if (!f) fail(ErrorCode::kIo, "SKIRT_KERNEL_DIR is set but " + path + " cannot be read");
    std::ostringstream os;
    os << f.rdbuf();
    return os.str();
  }
  for (size_t i = 0; i < detail::kEmbeddedKernelCount; ++i)
    if (name == detail::kEmbeddedKernels[i].name)
      return std::string(detail::kEmbeddedKernels[i].source, detail::kEmbeddedKernels[i].size);
  fail(ErrorCode::kInvalidArgument, "no embedded kernel program named '" + name + "'");
}

std::vector<std::string> kernel_program_names() {
  std::vector<std::string> v;
  for (size_t i = 0; i < detail::kEmbeddedKernelCount; ++i) v.push_back(detail::kEmbeddedKernels[i].name);
  return v;
}

}  // namespace skirt
