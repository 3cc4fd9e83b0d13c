// convoy-can as a process: the recorded candump file decodes to the expected JSON, every
// encode line decodes back to its command, bad input is exit code 2 with the argument
// and its range named.
//
// tests/data/vesc_candump.log holds frames built by hand from the firmware's layouts
// (see test_vesc_codec.cpp for the arithmetic): our own commands (SET_RPM, the servo,
// SET_DUTY, SET_CURRENT_BRAKE, PING), every status frame, a PONG, two packets the codec
// does not know (57 NOTIFY_BOOT, 65 BMS_STATUS_1), an 11-bit frame, a truncated STATUS,
// an error frame, a remote request, and one malformed line (line 16, odd hex digits).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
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

Outcome run(const std::string& args, const std::string& input = "") {
  return convoy::test::run_program(CONVOY_CAN_PATH, args, input);
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

// The expected decode of vesc_candump.log, written by hand (not produced by the tool).
std::vector<json> expected_log_json() {
  const auto base = [](double t, const char* id, const char* status) {
    return json{{"t", t}, {"iface", "can0"}, {"id", id}, {"status", status}};
  };
  auto with = [](json j, const json& more) {
    j.update(more);
    return j;
  };
  return {
      with(base(1700000000.0, "00000305", "ok"), {{"vesc_id", 5}, {"packet", "SET_RPM"}, {"erpm", 12000}, {"len", 4}}),
      with(base(1700000000.000150, "00000805", "ok"),
           {{"vesc_id", 5}, {"packet", "PROCESS_SHORT_BUFFER"}, {"sender_id", 254}, {"send_mode", 2},
            {"comm_command", 12}, {"servo", 0.5}, {"len", 5}}),
      with(base(1700000000.001, "00000905", "ok"),
           {{"vesc_id", 5}, {"packet", "STATUS"}, {"erpm", 12000}, {"current_a", 3.4}, {"duty", 0.25}, {"len", 8}}),
      with(base(1700000000.0011, "00000E05", "ok"),
           {{"vesc_id", 5}, {"packet", "STATUS_2"}, {"amp_hours_ah", 1.2345}, {"amp_hours_charged_ah", 0.5}, {"len", 8}}),
      with(base(1700000000.0012, "00000F05", "ok"),
           {{"vesc_id", 5}, {"packet", "STATUS_3"}, {"watt_hours_wh", 100.0}, {"watt_hours_charged_wh", 2.0}, {"len", 8}}),
      with(base(1700000000.0013, "00001005", "ok"),
           {{"vesc_id", 5}, {"packet", "STATUS_4"}, {"temp_fet_c", 45.6}, {"temp_motor_c", -5.2},
            {"current_in_a", 12.3}, {"pid_pos_deg", 180.0}, {"len", 8}}),
      with(base(1700000000.0014, "00001B05", "ok"),
           {{"vesc_id", 5}, {"packet", "STATUS_5"}, {"tachometer", -600}, {"v_in", 50.0}, {"len", 8}}),
      with(base(1700000000.0015, "00003A05", "ok"),
           {{"vesc_id", 5}, {"packet", "STATUS_6"}, {"adc1_v", 3.3}, {"adc2_v", 0.0}, {"adc3_v", 1.65}, {"ppm", -0.5},
            {"len", 8}}),
      with(base(1700000000.002, "00000005", "ok"), {{"vesc_id", 5}, {"packet", "SET_DUTY"}, {"duty", -0.25}, {"len", 4}}),
      with(base(1700000000.0021, "00000205", "ok"),
           {{"vesc_id", 5}, {"packet", "SET_CURRENT_BRAKE"}, {"current_a", 10.5}, {"len", 4}}),
      with(base(1700000000.0022, "00001105", "ok"), {{"vesc_id", 5}, {"packet", "PING"}, {"sender_id", 254}, {"len", 1}}),
      with(base(1700000000.0023, "000012FE", "ok"),
           {{"vesc_id", 254}, {"packet", "PONG"}, {"sender_id", 5}, {"hw_type", 2}, {"len", 2}}),
      with(base(1700000000.003, "00003905", "unknown_packet"), {{"vesc_id", 5}, {"packet", "UNKNOWN_57"}, {"len", 2}}),
      with(base(1700000000.0031, "00004105", "unknown_packet"), {{"vesc_id", 5}, {"packet", "UNKNOWN_65"}, {"len", 8}}),
      with(base(1700000000.0032, "00000123", "not_extended"), {{"packet", "NOT_EXTENDED"}, {"len", 4}}),
      // line 16 is the malformed one
      with(base(1700000000.0041, "00000905", "too_short"), {{"vesc_id", 5}, {"packet", "STATUS"}, {"len", 4}}),
      with(base(1700000000.0042, "00000004", "error"), {{"packet", "ERROR_FRAME"}, {"len", 8}}),
      with(base(1700000000.0043, "00000905", "error"), {{"packet", "REMOTE_REQUEST"}, {"len", 0}}),
  };
}

TEST(VescCli, RecordedCandumpDecodesToTheExpectedJson) {
  const Outcome r = run(std::string("decode ") + CONVOY_TEST_DATA_DIR + "/vesc_candump.log --json");
  EXPECT_EQ(r.exit_code, 2) << "one line is malformed";
  const auto got = lines(r.out);
  const auto want = expected_log_json();
  ASSERT_EQ(got.size(), want.size()) << r.out;
  for (std::size_t i = 0; i < want.size(); ++i) {
    json g = json::parse(got[i]);
    ASSERT_TRUE(g.contains("data")) << got[i];
    g.erase("data");  // the raw bytes are the input's; checked in the text test
    EXPECT_EQ(g, want[i]) << "output line " << i + 1 << ":\n got  " << g.dump() << "\n want " << want[i].dump();
  }
  EXPECT_NE(r.err.find("vesc_candump.log:16: malformed candump line"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("19 lines: 18 frames, 1 malformed"), std::string::npos) << r.err;
}

TEST(VescCli, TextOutputHasUnitsAndKeepsUnknownFrames) {
  const Outcome r = run(std::string("decode ") + CONVOY_TEST_DATA_DIR + "/vesc_candump.log");
  EXPECT_EQ(r.exit_code, 2);
  const auto got = lines(r.out);
  ASSERT_EQ(got.size(), 18U);
  EXPECT_EQ(got[0], "1700000000.000000 can0 00000305 SET_RPM vesc=5 erpm=12000 ERPM");
  EXPECT_EQ(got[2], "1700000000.001000 can0 00000905 STATUS vesc=5 erpm=12000 ERPM current=3.4 A duty=0.25");
  EXPECT_EQ(got[6], "1700000000.001400 can0 00001B05 STATUS_5 vesc=5 tachometer=-600 steps v_in=50 V");
  EXPECT_EQ(got[12], "1700000000.003000 can0 00003905 UNKNOWN_57 vesc=5 (unknown_packet) len=2 data=0000");
  EXPECT_EQ(got[14], "1700000000.003200 can0 00000123 NOT_EXTENDED len=4 data=DEADBEEF");
}

TEST(VescCli, CleanInputOnStdinExitsZero) {
  const Outcome r = run("decode --json", "(1.000000) can0 00000305#00002EE0\n\n  can0  00001B05   [8]  00 00 0C 35 01 F4 00 00\n");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto got = lines(r.out);
  ASSERT_EQ(got.size(), 2U);
  const json s5 = json::parse(got[1]);
  EXPECT_TRUE(s5["t"].is_null());  // the default format without -t has no time
  EXPECT_EQ(s5["packet"], "STATUS_5");
  EXPECT_EQ(s5["tachometer"], 3125);
  EXPECT_EQ(s5["v_in"], 50.0);
  EXPECT_NE(r.err.find("3 lines: 2 frames, 0 malformed, 1 blank"), std::string::npos) << r.err;
}

TEST(VescCli, MissingFileIsBadInput) {
  const Outcome r = run("decode /nonexistent/vesc.log");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot open /nonexistent/vesc.log"), std::string::npos) << r.err;
}

// A stream without newlines (/dev/zero, a binary file) must not grow one line without
// end: a line over 1024 characters is malformed and skipped, and the next one is read.
TEST(VescCli, OverlongLineIsMalformedAndTheNextLineIsRead) {
  const Outcome r = run("decode -", std::string(200000, '\0') + "\n(1.000000) can0 00000305#00002EE0\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("<stdin>:1: malformed candump line (longer than 1024 characters)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 lines: 1 frames, 1 malformed, 0 blank"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.out).size(), 1U);
}

TEST(VescCli, ADirectoryIsBadInput) {
  const Outcome r = run("decode /tmp");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/tmp is a directory, not a candump log"), std::string::npos) << r.err;
}

TEST(VescCli, EncodeSetRpm) {
  const Outcome r = run("encode SET_RPM 5 12000");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "cansend can0 00000305#00002EE0\n");
  EXPECT_EQ(run("encode SET_RPM 5 12000 --iface vcan0").out, "cansend vcan0 00000305#00002EE0\n");
  EXPECT_EQ(run("encode SERVO 5 0.5").out, "cansend can0 00000805#FE020C01F4\n");
  EXPECT_EQ(run("encode SERVO 5 0.5 --sender 3").out, "cansend can0 00000805#03020C01F4\n");
}

// What encode prints, made a candump -l line, decodes back to the command.
TEST(VescCli, EncodeOutputDecodesBack) {
  struct Case {
    const char* packet;
    const char* value;
    const char* decoded_as;
    const char* key;
    double want;
  };
  const Case cases[] = {
      {"SET_DUTY", "-0.25", "SET_DUTY", "duty", -0.25},
      {"SET_CURRENT", "12.5", "SET_CURRENT", "current_a", 12.5},
      {"SET_CURRENT_BRAKE", "3", "SET_CURRENT_BRAKE", "current_a", 3.0},
      {"SET_RPM", "-4000", "SET_RPM", "erpm", -4000.0},
      {"SET_POS", "123.456", "SET_POS", "pos_deg", 123.456},
      {"SET_CURRENT_REL", "0.5", "SET_CURRENT_REL", "current_rel", 0.5},
      {"SET_CURRENT_BRAKE_REL", "0.2", "SET_CURRENT_BRAKE_REL", "current_rel", 0.2},
      {"SET_CURRENT_HANDBRAKE", "4", "SET_CURRENT_HANDBRAKE", "current_a", 4.0},
      {"SET_CURRENT_HANDBRAKE_REL", "1", "SET_CURRENT_HANDBRAKE_REL", "current_rel", 1.0},
      {"SERVO", "0.75", "PROCESS_SHORT_BUFFER", "servo", 0.75},
  };
  for (const auto& c : cases) {
    const Outcome e = run(std::string("encode ") + c.packet + " 9 " + c.value);
    ASSERT_EQ(e.exit_code, 0) << c.packet << ": " << e.err;
    ASSERT_EQ(e.out.rfind("cansend can0 ", 0), 0U) << e.out;
    const std::string line = "(0.000000) can0 " + e.out.substr(13);
    const Outcome d = run("decode --json", line);
    ASSERT_EQ(d.exit_code, 0) << line << d.err;
    const json j = json::parse(lines(d.out).at(0));
    EXPECT_EQ(j["packet"], c.decoded_as) << line;
    EXPECT_EQ(j["vesc_id"], 9) << line;
    EXPECT_DOUBLE_EQ(j[c.key].get<double>(), c.want) << line;
  }
}

TEST(VescCli, BadEncodeInputNamesTheArgumentAndRange) {
  struct Case {
    const char* args;
    const char* message;
  };
  const Case cases[] = {
      {"encode SET_DUTY 5 2", "VALUE '2' for SET_DUTY is not a number in the allowed range [-1, 1]"},
      {"encode SET_DUTY 5 nan", "VALUE 'nan' for SET_DUTY is not a number in the allowed range [-1, 1]"},
      {"encode SET_RPM 5 abc", "VALUE 'abc' for SET_RPM is not a number in the allowed range [-500000, 500000] ERPM"},
      {"encode SET_CURRENT 5 inf", "VALUE 'inf' for SET_CURRENT is not a number in the allowed range [-500, 500] A"},
      {"encode SET_CURRENT_BRAKE 5 -1", "VALUE '-1' for SET_CURRENT_BRAKE is not a number in the allowed range [0, 500] A"},
      {"encode SERVO 5 1.5", "VALUE '1.5' for SERVO is not a number in the allowed range [0, 1]"},
      {"encode SET_RPM 256 1", "VESC_ID '256' is not an integer in the allowed range [0, 255]"},
      {"encode SET_RPM x 1", "VESC_ID 'x' is not an integer in the allowed range [0, 255]"},
      {"encode SERVO 5 0.5 --sender 300", "--sender '300' is not an integer in the allowed range [0, 255]"},
      {"encode SET_SPEED 5 1", "PACKET 'SET_SPEED' is not one of: SET_DUTY [-1, 1], SET_CURRENT [-500, 500] A"},
      {"encode SET_RPM 5", "VALUE is required"},
      {"frobnicate", "A subcommand is required"},
  };
  for (const auto& c : cases) {
    const Outcome r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_TRUE(r.out.empty()) << c.args << ": " << r.out;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
  }
}

}  // namespace
