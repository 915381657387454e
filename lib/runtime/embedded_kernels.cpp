// embedded_kernels.cpp: lookup of embedded kernel sources, with the SKIRT_KERNEL_DIR developer override.
#include "runtime/embedded_kernels.hpp"

#include <cstdlib>

#include "base/error.hpp"
#include "base/fsutil.hpp"

namespace skirt {

std::string kernel_source(const std::string& name) {
  if (const char* dir = std::getenv("SKIRT_KERNEL_DIR"); dir && *dir) {
    const std::string path = std::string(dir) + "/" + name + ".cl";
    try {
      const std::vector<unsigned char> bytes = read_file(path, 16 << 20);
      return std::string(bytes.begin(), bytes.end());
    } catch (const Error& e) {
      fail(ErrorCode::kIo, std::string("SKIRT_KERNEL_DIR is set but ") + e.what());
    }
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
