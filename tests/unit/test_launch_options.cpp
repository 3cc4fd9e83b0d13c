// convoy-launch's command line (app/launch/options.cpp, built here from its source): the
// --truck-env I:NAME=VALUE flag and the faults' I@T values, parsed and refused as the
// launcher parses and refuses them (the same messages, exit code 2).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "options.hpp"

namespace convoy::launch {
namespace {

struct Parsed {
  CommandLine cl;
  std::string err;
};

// parse_command_line over `args` (after "convoy-launch"), its stderr kept.
Parsed parse(std::vector<std::string> args) {
  args.insert(args.begin(), "convoy-launch");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  testing::internal::CaptureStderr();
  Parsed p{parse_command_line(static_cast<int>(args.size()), argv.data()), ""};
  p.err = testing::internal::GetCapturedStderr();
  return p;
}

TEST(LaunchOptions, TruckEnvIsTruckNameAndValueInTheOrderGiven) {
  const auto p = parse({"--trucks", "3", "--truck-env", "2:LD_PRELOAD=/x/libclock_shift.so", "--truck-env",
                        "2:CONVOY_CLOCK_SHIFT=0.3@5", "--truck-env", "3:_A1=a=b:c", "--truck-env", "1:EMPTY="});
  ASSERT_FALSE(p.cl.exit_code) << p.err;
  const auto& env = p.cl.options.truck_env;
  ASSERT_EQ(env.size(), 4u);
  EXPECT_EQ(env[0].truck, 2);
  EXPECT_EQ(env[0].name, "LD_PRELOAD");
  EXPECT_EQ(env[0].value, "/x/libclock_shift.so");
  EXPECT_EQ(env[1].truck, 2);
  EXPECT_EQ(env[1].name, "CONVOY_CLOCK_SHIFT");
  EXPECT_EQ(env[1].value, "0.3@5");
  EXPECT_EQ(env[2].truck, 3);
  EXPECT_EQ(env[2].name, "_A1");
  EXPECT_EQ(env[2].value, "a=b:c");  // the value is everything after the first '='
  EXPECT_EQ(env[3].truck, 1);
  EXPECT_EQ(env[3].name, "EMPTY");
  EXPECT_EQ(env[3].value, "");
  EXPECT_TRUE(p.err.empty()) << p.err;
}

TEST(LaunchOptions, NoTruckEnvByDefault) {
  const auto p = parse({});
  ASSERT_FALSE(p.cl.exit_code) << p.err;
  EXPECT_TRUE(p.cl.options.truck_env.empty());
}

TEST(LaunchOptions, TruckEnvOfATruckOutsideTheConvoyIsAUsageErrorNamingTheValue) {
  for (const char* bad : {"0:A=1", "4:A=1", "99:A=1"}) {
    const auto p = parse({"--trucks", "3", "--truck-env", bad});
    ASSERT_TRUE(p.cl.exit_code) << bad;
    EXPECT_EQ(*p.cl.exit_code, kExitUsage);
    EXPECT_EQ(p.err, "convoy-launch: --truck-env '" + std::string(bad) + "': truck " +
                         std::string(bad).substr(0, std::string(bad).find(':')) +
                         " is not one of the convoy's (expected I:NAME=VALUE with 1 <= I <= 3)\n");
  }
  // --trucks given after --truck-env counts all the same.
  const auto p = parse({"--truck-env", "5:A=1", "--trucks", "5"});
  EXPECT_FALSE(p.cl.exit_code) << p.err;
}

TEST(LaunchOptions, TruckEnvWithoutATruckIndexOrColonIsAUsageError) {
  for (const char* bad : {"A=1", ":A=1", "x:A=1", "-1:A=1", "+2:A=1", " 2:A=1", "2.0:A=1", "1234:A=1", ""}) {
    const auto p = parse({"--trucks", "3", "--truck-env", bad});
    ASSERT_TRUE(p.cl.exit_code) << "'" << bad << "'";
    EXPECT_EQ(*p.cl.exit_code, kExitUsage);
    EXPECT_EQ(p.err, "convoy-launch: --truck-env '" + std::string(bad) + "': expected I:NAME=VALUE with 1 <= I <= 3\n");
  }
}

TEST(LaunchOptions, TruckEnvWithoutEqualsIsAUsageError) {
  const auto p = parse({"--trucks", "3", "--truck-env", "2:LD_PRELOAD"});
  ASSERT_TRUE(p.cl.exit_code);
  EXPECT_EQ(*p.cl.exit_code, kExitUsage);
  EXPECT_EQ(p.err, "convoy-launch: --truck-env '2:LD_PRELOAD': no '=' (expected I:NAME=VALUE with 1 <= I <= 3)\n");
}

TEST(LaunchOptions, TruckEnvWithABadNameIsAUsageErrorNamingTheName) {
  for (const char* raw : {"", "1A", "A-B", "A B", "A.B", "\xc3\xa9"}) {
    const std::string name = raw;
    const std::string value = "2:" + name + "=1";
    const auto p = parse({"--trucks", "3", "--truck-env", value});
    ASSERT_TRUE(p.cl.exit_code) << value;
    EXPECT_EQ(*p.cl.exit_code, kExitUsage);
    EXPECT_EQ(p.err, "convoy-launch: --truck-env '" + value + "': '" + name +
                         "' is not an environment variable name ([A-Za-z_][A-Za-z0-9_]*)\n");
  }
}

TEST(LaunchOptions, TruckEnvGivingOneNameTwiceForOneTruckIsAUsageError) {
  const auto p = parse({"--trucks", "3", "--truck-env", "2:A=1", "--truck-env", "3:A=1", "--truck-env", "2:A=2"});
  ASSERT_TRUE(p.cl.exit_code);
  EXPECT_EQ(*p.cl.exit_code, kExitUsage);
  EXPECT_EQ(p.err, "convoy-launch: --truck-env '2:A=2': A is given twice for truck 2\n");
}

TEST(LaunchOptions, TruckEnvIsInTheHelp) {
  testing::internal::CaptureStdout();
  const auto p = parse({"--help"});
  const std::string help = testing::internal::GetCapturedStdout();
  ASSERT_TRUE(p.cl.exit_code);
  EXPECT_EQ(*p.cl.exit_code, kExitOk);
  EXPECT_NE(help.find("--truck-env"), std::string::npos) << help;
  EXPECT_NE(help.find("I:NAME=VALUE"), std::string::npos) << help;
}

TEST(LaunchOptions, ParseTruckEnvSaysWhatIsWrong) {
  std::string why;
  const auto e = parse_truck_env("1:PATH=/bin", 1, why);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->truck, 1);
  EXPECT_EQ(e->name, "PATH");
  EXPECT_EQ(e->value, "/bin");
  EXPECT_FALSE(parse_truck_env("2:PATH=/bin", 1, why));
  EXPECT_EQ(why, "truck 2 is not one of the convoy's (expected I:NAME=VALUE with 1 <= I <= 1)");
}

TEST(LaunchOptions, FaultsStillParseBesideTruckEnv) {
  const auto p = parse({"--trucks", "3", "--kill", "2@10", "--truck-env", "2:A=1", "--pause", "3@1-2"});
  ASSERT_FALSE(p.cl.exit_code) << p.err;
  ASSERT_EQ(p.cl.options.faults.size(), 2u);
  EXPECT_EQ(p.cl.options.faults[0].kind, FaultEvent::kKill);
  EXPECT_EQ(p.cl.options.faults[1].kind, FaultEvent::kPause);
  const auto q = parse({"--trucks", "3", "--kill", "4@10"});
  ASSERT_TRUE(q.cl.exit_code);
  EXPECT_EQ(q.err, "convoy-launch: --kill '4@10': expected I@T with 1 <= I <= 3\n");
  EXPECT_FALSE(parse_fault("2@5-4", FaultEvent::kCut));
  EXPECT_TRUE(parse_fault("2@4-5", FaultEvent::kCut));
}

TEST(LaunchOptions, RestartIsAKillAndAStartAfterTheDelay) {
  const auto p = parse({"--trucks", "3", "--restart", "2@10", "--restart", "3@12.5:0.5"});
  ASSERT_FALSE(p.cl.exit_code) << p.err;
  const auto& f = p.cl.options.faults;
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].kind, FaultEvent::kRestart);
  EXPECT_EQ(f[0].truck, 2);
  EXPECT_DOUBLE_EQ(f[0].t0, 10.0);
  EXPECT_DOUBLE_EQ(f[0].t1, 10.0 + kRestartDelayS);  // the unit's RestartSec
  EXPECT_DOUBLE_EQ(f[1].t0, 12.5);
  EXPECT_DOUBLE_EQ(f[1].t1, 13.0);
  EXPECT_STREQ(fault_name(f[0].kind), "restart");
}

TEST(LaunchOptions, ARestartOutsideTheConvoyOrWithABadDelayIsAUsageError) {
  for (const char* bad : {"4@10", "2@10:", "2@10:0", "2@10:-1", "2@10:61", "2@-1", "2@10:1x", "2"}) {
    const auto p = parse({"--trucks", "3", "--restart", bad});
    EXPECT_EQ(p.cl.exit_code, kExitUsage) << bad;
    EXPECT_NE(p.err.find(std::string("convoy-launch: --restart '") + bad +
                         "': expected I@T[:DELAY] with 1 <= I <= 3 and 0 < DELAY <= 60"),
              std::string::npos)
        << p.err;
  }
}

}  // namespace
}  // namespace convoy::launch
