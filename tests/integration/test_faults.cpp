// The fault campaign as a process (label faults): `convoy-sim faults --json` runs every
// scenario of config/scenarios/faults/ and every row passes; a criterion that fails is
// exit code 1 and named; a folder without fault scenarios, or one without a check, is
// bad input (exit code 2).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_program.hpp"

namespace {

using nlohmann::json;

using convoy::test::Outcome;

Outcome run(const std::string& args) { return convoy::test::run_program(CONVOY_SIM_PATH, args); }

// A folder of this process's own under the test temp dir.
std::string temp_folder(const char* name) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / (std::string(name) + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

// The campaign's rows, in the order of their files. Every one passes on this build; a row
// that stops passing fails here by name.
const std::vector<std::string> kRows = {"burst_loss_30",   "burst_loss_50",          "loss_90_straight_8mps",
                                        "latency_200ms",   "outage_hard_stop",       "outage_brake_at_limit",
                                        "stall_follower",  "odometry_jump",          "solver_divergence",
                                        "lidar_false_position", "outage_2s_degrade",  "outage_10s_degrade"};

}  // namespace

TEST(FaultCampaign, EveryRowPasses) {
  const Outcome o = run("faults --json --no-timing");
  ASSERT_EQ(o.err, "");
  const json rows = json::parse(o.out);
  ASSERT_TRUE(rows.is_array());
  ASSERT_EQ(rows.size(), kRows.size());
  for (std::size_t i = 0; i < kRows.size(); ++i) {
    const json& r = rows[i];
    SCOPED_TRACE(kRows[i]);
    EXPECT_EQ(r.at("name"), kRows[i]);
    for (const char* key : {"file", "injects", "criterion", "figure", "failures", "min_gap_m", "collisions",
                            "nonfinite_commands", "loss", "max_offset_m", "stops", "drives", "run"}) {
      EXPECT_TRUE(r.contains(key)) << key;
    }
    EXPECT_TRUE(r.at("pass").get<bool>()) << r.at("failures").dump();
    EXPECT_TRUE(r.at("failures").empty());
    EXPECT_EQ(r.at("collisions"), 0);
    EXPECT_EQ(r.at("nonfinite_commands"), 0);
    for (const json& s : r.at("stops")) EXPECT_TRUE(s.at("pass").get<bool>()) << s.dump();
    for (const json& d : r.at("drives")) EXPECT_TRUE(d.at("pass").get<bool>()) << d.dump();
  }
  // Every row passed: exit code 0.
  EXPECT_EQ(o.exit_code, 0);
  // The losses the rows inject are the losses measured (the link's own count).
  EXPECT_NEAR(rows[0].at("loss").get<double>(), 0.30, 0.02);
  EXPECT_NEAR(rows[1].at("loss").get<double>(), 0.50, 0.02);
  EXPECT_NEAR(rows[2].at("loss").get<double>(), 0.90, 0.01);
  // The stops were checked: three trucks in each outage row, two in the stall row, where
  // truck 1 drives on (degrade, don't stop), as all three do in the degrade rows.
  EXPECT_EQ(rows[4].at("stops").size(), 3u);
  EXPECT_EQ(rows[5].at("stops").size(), 3u);
  EXPECT_EQ(rows[6].at("stops").size(), 2u);
  EXPECT_EQ(rows[6].at("drives").size(), 1u);
  EXPECT_EQ(rows[10].at("drives").size(), 3u);
  EXPECT_EQ(rows[11].at("drives").size(), 3u);
}

TEST(FaultCampaign, TheTablePrintsOneRowPerScenario) {
  const Outcome o = run("faults --no-timing");
  EXPECT_EQ(o.exit_code, 0) << o.err;
  for (const auto& name : kRows) EXPECT_NE(o.out.find("| " + name + " |"), std::string::npos) << name;
  EXPECT_EQ(o.out.find("FAIL"), std::string::npos) << o.out;
}

TEST(FaultCampaign, AFailingCriterionIsExitCodeOneAndNamed) {
  const Outcome o = run("faults --json --no-timing --scenarios " + std::string(CONVOY_TEST_DATA_DIR) + "/faults_fail");
  EXPECT_EQ(o.exit_code, 1) << o.err;
  const json rows = json::parse(o.out);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_FALSE(rows[0].at("pass").get<bool>());
  ASSERT_EQ(rows[0].at("failures").size(), 1u);
  EXPECT_NE(rows[0].at("failures")[0].get<std::string>().find("is not above 50.000 m"), std::string::npos)
      << rows[0].dump();
  const Outcome text = run("faults --scenarios " + std::string(CONVOY_TEST_DATA_DIR) + "/faults_fail");
  EXPECT_EQ(text.exit_code, 1);
  EXPECT_NE(text.out.find("| FAIL; min gap"), std::string::npos) << text.out;
}

TEST(FaultCampaign, AScenarioWithoutACheckOrAFolderWithoutScenariosIsBadInput) {
  const std::string dir = temp_folder("convoy_faults_nocheck");
  std::ofstream(dir + "/plain.yaml") << "name: plain\nduration_s: 5\ntrucks: 2\ntarget_speed: 3\npath: {type: line, length: 100}\n";
  Outcome o = run("faults --scenarios " + dir);
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("plain.yaml: no 'check' section"), std::string::npos) << o.err;
  EXPECT_EQ(o.out, "");  // nothing ran
  std::ofstream(dir + "/plain.yaml") << "name: plain\nduration_s: 5\ntrucks: 2\ntarget_speed: 3\npath: {type: line, length: 100}\n"
                                        "check: {min_gap_m: 0.5, colour: red}\n";
  o = run("faults --scenarios " + dir);
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("plain.yaml:6: unknown key 'check.colour'"), std::string::npos) << o.err;
  std::filesystem::remove(dir + "/plain.yaml");
  o = run("faults --scenarios " + dir);
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("no fault scenarios (*.yaml) in the folder"), std::string::npos) << o.err;
  std::filesystem::remove_all(dir);
}
