// bounded_child.hpp: runs a check in a forked child under a time and address-space limit, so a test of
// a former hang or unbounded allocation fails (reporting why) instead of hanging or exhausting memory.
// Header-only: the C API tests, which link the public library only, use it too. Call it before the
// process starts other threads where possible (a forked child inherits only the calling thread).
#pragma once

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <functional>
#include <string>

namespace skirt::test {

// "ok", or what went wrong: "check failed", "timed out after N s", "killed by signal S".
inline std::string run_bounded(const std::function<bool()>& check, unsigned seconds, uint64_t max_address_space) {
  const pid_t pid = ::fork();
  if (pid < 0) return "fork failed";
  if (pid == 0) {
    const rlimit as{static_cast<rlim_t>(max_address_space), static_cast<rlim_t>(max_address_space)};
    ::setrlimit(RLIMIT_AS, &as);
    ::alarm(seconds);  // SIGALRM's default action ends the child
    bool ok = false;
    try {
      ok = check();
    } catch (...) {
      ok = false;
    }
    ::_exit(ok ? 0 : 1);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status) == 0 ? "ok" : "check failed";
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM) return "timed out after " + std::to_string(seconds) + " s";
  return "killed by signal " + std::to_string(WIFSIGNALED(status) ? WTERMSIG(status) : -1);
}

}  // namespace skirt::test
