#pragma once
// Runs one of our programs as a process and keeps what it said: the tests of the command
// lines (convoy-can, convoy-sim faults). Arguments go through the shell: no shell
// metacharacters in them.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace convoy::test {

struct Outcome {
  int exit_code = -1;
  std::string out, err;
};

// `program` with `args`, its stdin `input`; stdout and stderr kept apart. Files of this
// process's own: ctest runs the tests of one binary in parallel.
inline Outcome run_program(const std::string& program, const std::string& args, const std::string& input = "") {
  const std::string stem = ::testing::TempDir() + "convoy_run_" + std::to_string(getpid()) + "_";
  const std::string in_file = stem + "in.txt", err_file = stem + "err.txt";
  std::ofstream(in_file) << input;
  const std::string cmd = program + " " + args + " <" + in_file + " 2>" + err_file;
  Outcome r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p != nullptr) {
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
    const int status = pclose(p);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::stringstream e;
    e << std::ifstream(err_file).rdbuf();
    r.err = e.str();
  }
  std::remove(in_file.c_str());
  std::remove(err_file.c_str());
  return r;
}

}  // namespace convoy::test
