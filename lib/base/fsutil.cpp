// fsutil.cpp: whole-file reads of regular files only, atomic writes (temp file + fsync + rename) and the
// clean-up of temp files left by killed writers.
#include "base/fsutil.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "base/error.hpp"

namespace skirt {

namespace {

std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO (named pipe)";
  if (S_ISCHR(m) || S_ISBLK(m)) return "a device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

// The test hook SKIRT_TEST_KILL_IN_WRITE="<suffix>:<n>": true for the n-th (1-based) write in this
// process of a file whose path ends in <suffix>; write_file_atomic then kills the process with SIGKILL
// halfway through writing the temp file, as a kill mid-write would (tests/test_model_killsafe.cpp).
bool kill_in_this_write(const std::string& path) {
  static const char* spec = std::getenv("SKIRT_TEST_KILL_IN_WRITE");
  if (!spec || !*spec) return false;
  static std::atomic<long> seen{0};
  const std::string s = spec;
  const size_t colon = s.rfind(':');
  if (colon == std::string::npos) return false;
  const std::string suffix = s.substr(0, colon);
  const long n = std::strtol(s.c_str() + colon + 1, nullptr, 10);
  if (path.size() < suffix.size() || path.compare(path.size() - suffix.size(), suffix.size(), suffix) != 0)
    return false;
  return ++seen == n;
}

}  // namespace

std::vector<unsigned char> read_file(const std::string& path, uint64_t max_bytes) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) fail(ErrorCode::kIo, path + ": cannot open for reading (" + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    fail(ErrorCode::kIo, path + ": cannot stat (" + why + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    fail(ErrorCode::kIo, path + ": is " + kind_of(st.st_mode) + ", expected a regular file");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes) {
    ::close(fd);
    fail(ErrorCode::kIo, path + ": " + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes) +
                             " bytes skirt reads from one file");
  }
  std::vector<unsigned char> out(static_cast<size_t>(size));
  size_t got = 0;
  while (got < out.size()) {
    const ssize_t r = ::read(fd, out.data() + got, out.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      fail(ErrorCode::kIo, path + ": read failed (" + why + ")");
    }
    if (r == 0) break;  // the file shrank while we read it: keep what is there
    got += static_cast<size_t>(r);
  }
  ::close(fd);
  out.resize(got);
  return out;
}

bool is_regular_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

void write_file_atomic(const std::string& path, const void* data, size_t bytes) {
  static std::atomic<unsigned> counter{0};
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(ErrorCode::kIo, path + ": cannot create temp file (" + std::strerror(errno) + ")");
  const char* p = static_cast<const char*>(data);
  size_t left = bytes;
  if (kill_in_this_write(path)) {  // tests only: die as a SIGKILL mid-write would, half the bytes written
    [[maybe_unused]] const ssize_t w = ::write(fd, p, bytes / 2);
    ::raise(SIGKILL);
  }
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      fail(ErrorCode::kIo, path + ": write failed (" + why + ")");
    }
    p += w;
    left -= static_cast<size_t>(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    fail(ErrorCode::kIo, path + ": flush failed (" + std::strerror(errno) + ")");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    fail(ErrorCode::kIo, path + ": rename failed (" + why + ")");
  }
}

int remove_stale_temp_files(const std::string& dir, const std::string& suffix) {
  DIR* d = ::opendir(dir.c_str());
  if (!d) return 0;
  const std::string mark = suffix + ".tmp.";
  int removed = 0;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    const size_t at = name.rfind(mark);
    if (at == std::string::npos) continue;
    // The rest must be "<pid>.<n>", both decimal.
    const std::string rest = name.substr(at + mark.size());
    const size_t dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos || dot + 1 == rest.size() || dot > 10 ||
        rest.find_first_not_of("0123456789.") != std::string::npos || rest.find('.', dot + 1) != std::string::npos)
      continue;
    const long long pid = std::stoll(rest.substr(0, dot));
    const bool alive = pid > 0 && pid <= INT32_MAX && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
    if (alive) continue;  // its writer may still be writing
    const std::string full = dir + "/" + name;
    if (is_regular_file(full) && ::unlink(full.c_str()) == 0) ++removed;
  }
  ::closedir(d);
  return removed;
}

bool make_dirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  return std::filesystem::is_directory(path, ec);
}

}  // namespace skirt
