// error.hpp: the internal exception type. Internal C++ throws skirt::Error carrying an ErrorCode (the
// same numbers as the public skirt_status) and a message a person can act on; the C API catches it.
#pragma once

#include <stdexcept>
#include <string>

namespace skirt {

// Mirrors skirt_status in capi/skirt.h (values checked there with static_assert).
enum class ErrorCode : int {
  kOk = 0,
  kInvalidArgument = 1,  // a bad value: NULL pointer, out-of-range option, unknown key
  kInvalidSize = 2,      // array sizes that do not match
  kInvalidValue = 3,     // NaN/Inf or otherwise unusable numbers
  kIo = 4,               // a file could not be opened, read, written or renamed
  kFormat = 5,           // a file is malformed or damaged
  kVersion = 6,          // a file from a newer version of skirt
  kNoDevice = 7,         // no OpenCL platform/device matches
  kDevice = 8,           // an OpenCL call failed
  kBuild = 9,            // a kernel failed to compile (message holds the build log)
  kOutOfMemory = 10,     // host or device allocation failed
  kCancelled = 11,       // a progress callback asked to stop
  kUnsupported = 12,     // the device or build lacks a required feature
  kInternal = 13,        // a bug: please report
};

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

// Throws Error(code, message); a function so call sites stay one line.
[[noreturn]] inline void fail(ErrorCode code, const std::string& message) { throw Error(code, message); }

// Throws kInvalidArgument/kInvalidSize when cond is false.
inline void require(bool cond, ErrorCode code, const std::string& message) {
  if (!cond) fail(code, message);
}

}  // namespace skirt
