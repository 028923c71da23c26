#include "uav/fatal.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace uav::fatal {
namespace {

// Set once per process before any thread may fail (report_terminate); read by the handler.
char g_program[64] = "uav";

[[noreturn]] void on_terminate() {
  const std::exception_ptr e = std::current_exception();
  const std::string why =
      e ? "uncaught exception: " + describe(e)
        : std::string(
              "std::terminate without an exception (a joinable std::thread destroyed, "
              "or a second exception during unwinding)");
  const std::string line = std::string(g_program) + ": error: " + why + "\n";
  // write(2), not stdio: the thread that failed may hold a stdio lock.
  const ssize_t n = ::write(STDERR_FILENO, line.data(), line.size());
  (void)n;
  // Not abort(): the cause is printed, the exit status says failure, and no core is left.
  std::_Exit(1);
}

}  // namespace

std::string describe(const std::exception_ptr& e) {
  if (!e) return "no exception";
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "an exception that is not a std::exception";
  }
}

void report_terminate(const std::string& program) {
  std::snprintf(g_program, sizeof g_program, "%s", program.c_str());
  std::set_terminate(on_terminate);
}

int guarded_main(const std::string& program, const std::function<int()>& body) {
  report_terminate(program);
  try {
    return body();
  } catch (...) {
    std::fprintf(stderr, "%s: error: %s\n", program.c_str(),
                 describe(std::current_exception()).c_str());
    return 1;
  }
}

std::string program_of(int argc, char** argv, const char* fallback) {
  if (argc < 1 || argv[0] == nullptr || *argv[0] == '\0') return fallback;
  const char* slash = std::strrchr(argv[0], '/');
  return slash != nullptr ? slash + 1 : argv[0];
}

}  // namespace uav::fatal
