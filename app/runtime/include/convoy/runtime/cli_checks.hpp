#pragma once
// Command-line checks the executables share. CLI11's Range lets NaN through (every
// comparison with NaN is false) and an unsigned option takes "-1" as a huge number, so
// numbers are checked as text: the whole of it, finite, and within the range.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

namespace convoy::runtime {

inline std::string range_text(double lo, double hi, const char* unit) {
  std::string s = "[" + CLI::detail::to_string(lo) + ", " + CLI::detail::to_string(hi) + "]";
  return unit && *unit ? s + " " + unit : s;
}

// A finite number in [lo, hi].
inline CLI::Validator finite_in(double lo, double hi, const char* unit = "") {
  return CLI::Validator(
      [lo, hi, unit](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v) || v < lo ||
            v > hi) {
          return "'" + text + "' is not a finite number in " + range_text(lo, hi, unit);
        }
        return {};
      },
      "FINITE in " + range_text(lo, hi, unit));
}

// A whole number in [lo, hi], written as digits (no sign, no exponent).
inline CLI::Validator whole_in(unsigned long long lo, unsigned long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 20 && text.find_first_not_of("0123456789") == std::string::npos;
        errno = 0;
        const unsigned long long v = digits ? std::strtoull(text.c_str(), nullptr, 10) : 0;
        if (!digits || errno == ERANGE || v < lo || v > hi) {
          return "'" + text + "' is not a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
        }
        return {};
      },
      "WHOLE in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

// An output file that can be written, found out when the program starts rather than
// after a whole run: opened for writing without blocking (created and removed again when
// it was not there, so a refused start leaves nothing behind). A pipe or terminal
// (/dev/stdout) is fine; a FIFO nobody reads is refused, since opening it would hang.
inline std::string output_file_problem(const std::string& file) {
  struct stat before {};
  const bool existed = ::stat(file.c_str(), &before) == 0;
  if (existed && S_ISDIR(before.st_mode)) return "'" + file + "' is a directory";
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd < 0 && errno == ENXIO) return "'" + file + "' is a FIFO that no process reads";
  if (fd < 0) return "cannot write '" + file + "': " + std::strerror(errno);
  ::close(fd);
  if (!existed) ::unlink(file.c_str());
  return {};
}

// An output directory: created (with its parents) if missing, and a file can be made in it.
inline std::string output_dir_problem(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return "cannot create the directory '" + dir + "': " + ec.message();
  if (!std::filesystem::is_directory(dir, ec)) return "'" + dir + "' is not a directory";
  std::string probe = dir + "/.convoy-write-test-XXXXXX";
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) return "cannot write in the directory '" + dir + "': " + std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return {};
}

inline CLI::Validator writable_file() {
  return CLI::Validator([](std::string& f) { return output_file_problem(f); }, "FILE (writable)");
}
inline CLI::Validator writable_dir() {
  return CLI::Validator([](std::string& d) { return output_dir_problem(d); }, "DIR (created, writable)");
}

}  // namespace convoy::runtime
