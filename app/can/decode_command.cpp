// convoy-can decode: candump lines in, one decoded line (or JSON object) per frame out.
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "frame_format.hpp"

namespace convoy::can_tool {
namespace {

struct Counts {
  long lines = 0, frames = 0, blank = 0, malformed = 0;
};

// A candump line is under 100 characters (CAN FD under 300). Longer is no candump line,
// and reading it whole would let a stream without newlines (/dev/zero) grow without end.
constexpr std::size_t kMaxLine = 1024;

// One line into `text`, at most kMaxLine characters; false at the end of the stream.
// `too_long`: the line was longer, and the rest of it was skipped.
bool read_line(std::istream& in, std::string& text, bool& too_long) {
  text.clear();
  too_long = false;
  std::streambuf* sb = in.rdbuf();
  bool any = false;
  for (int ch = sb->sbumpc(); ch != std::char_traits<char>::eof(); ch = sb->sbumpc()) {
    any = true;
    if (ch == '\n') return true;
    if (text.size() < kMaxLine) {
      text.push_back(static_cast<char>(ch));
    } else {
      too_long = true;
    }
  }
  return any;
}

void decode_stream(std::istream& in, const std::string& name, const DecodeArgs& a, Counts& c) {
  std::string text;
  bool too_long = false;
  while (read_line(in, text, too_long)) {
    ++c.lines;
    if (too_long) {
      ++c.malformed;
      std::fprintf(stderr, "convoy-can: %s:%ld: malformed candump line (longer than %zu characters)\n", name.c_str(),
                   c.lines, kMaxLine);
      continue;
    }
    const auto r = hal::candump::parse_line(text);
    if (r.status == hal::candump::ParseStatus::kBlank) {
      ++c.blank;
      continue;
    }
    if (r.status == hal::candump::ParseStatus::kMalformed) {
      ++c.malformed;
      std::fprintf(stderr, "convoy-can: %s:%ld: malformed candump line (%s): %s\n", name.c_str(), c.lines, r.why,
                   text.c_str());
      continue;
    }
    ++c.frames;
    const auto d = hal::vesc::decode(r.line.frame);
    if (a.json) {
      std::cout << to_json(r.line, d).dump() << '\n';
    } else {
      std::cout << to_text(r.line, d) << '\n';
    }
  }
}

}  // namespace

int run_decode(const DecodeArgs& a) {
  Counts c;
  if (a.file == "-") {
    decode_stream(std::cin, "<stdin>", a, c);
  } else {
    // A pipe or a serial device is a stream of lines too; a directory is nothing.
    struct stat st {};
    if (::stat(a.file.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
      std::fprintf(stderr, "convoy-can: %s is a directory, not a candump log\n", a.file.c_str());
      return kExitBadInput;
    }
    std::ifstream in(a.file);
    if (!in) {
      std::fprintf(stderr, "convoy-can: cannot open %s\n", a.file.c_str());
      return kExitBadInput;
    }
    decode_stream(in, a.file, a, c);
  }
  std::cout.flush();
  std::fprintf(stderr, "convoy-can: %ld lines: %ld frames, %ld malformed, %ld blank\n", c.lines, c.frames,
               c.malformed, c.blank);
  return c.malformed > 0 ? kExitBadInput : kExitOk;
}

}  // namespace convoy::can_tool
