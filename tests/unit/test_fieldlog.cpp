// The field log's own pieces: records defined once (schema, CDR both ways, columns), the
// MCAP writer and reader, a cut file read up to its cut, rotation and a failing disk.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "convoy/fieldlog/cdr.hpp"
#include "convoy/fieldlog/field_log.hpp"
#include "convoy/fieldlog/log_file.hpp"
#include "convoy/fieldlog/mcap_reader.hpp"

namespace {

using namespace convoy::fieldlog;
namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("convoy-fieldlog-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

Period sample_period(int k) {
  Period p;
  p.t = 0.02 * k;
  p.t_real_ns = 1'700'000'000'000'000'000 + k * 20'000'000LL;
  p.period = static_cast<std::uint64_t>(k);
  p.ego_have = true;
  p.odom_px = 1.0 / 3.0 + k;
  p.odom_yaw = -0.1;
  p.lead.heard = true;
  p.lead.px = 12.5;
  p.lead.mode = 2;
  p.lead.received_ns = 123456789;
  p.follow.untrusted = true;
  p.grid_seq = 77;
  p.cmd_speed = std::nextafter(5.0, 6.0);  // the last bit must survive
  p.cmd_steer_out = -0.0;
  p.mode = 2;
  p.planner_path = -1;
  p.plan_n = 41;
  for (int i = 0; i < kPlanStates; ++i) p.plan_px[static_cast<std::size_t>(i)] = 0.1 * i;
  p.step_ns = 29'000;
  return p;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(FieldLogRecords, TheSchemaListsEveryFieldWithItsUnit) {
  const std::string s = schema_text<Period>();
  EXPECT_NE(s.find("float64 odom_px  # [m] "), std::string::npos) << s;
  EXPECT_NE(s.find("float64 lead_px  # [m] "), std::string::npos);   // groups prefix their fields
  EXPECT_NE(s.find("bool follow_untrusted  # [-] "), std::string::npos);
  EXPECT_NE(s.find("float64[10] plan_px  # [m] "), std::string::npos);
  EXPECT_NE(s.find("int64 step_ns  # [ns] "), std::string::npos);
  EXPECT_NE(schema_text<Grid>().find("uint32[] cell  # [-]"), std::string::npos);
  EXPECT_NE(schema_text<ModeChange>().find("string to_name"), std::string::npos);
  // Every line has a type, a name and a unit in brackets.
  std::istringstream in(s);
  int lines = 0;
  for (std::string line; std::getline(in, line); ++lines) {
    EXPECT_NE(line.find("  # ["), std::string::npos) << line;
  }
  EXPECT_EQ(lines, static_cast<int>(columns<Period>().names.size()) - 4 * (kPlanStates - 1));
}

TEST(FieldLogRecords, CdrRoundTripsBitForBit) {
  const Period a = sample_period(3);
  std::vector<std::uint8_t> bytes;
  encode(a, bytes);
  ASSERT_GE(bytes.size(), 4u);
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01);  // CDR_LE
  Period b;
  decode(bytes.data(), bytes.size(), b);
  EXPECT_EQ(column_values(a), column_values(b));
  EXPECT_TRUE(same_bits(a.cmd_speed, b.cmd_speed));
  EXPECT_TRUE(std::signbit(b.cmd_steer_out));
  EXPECT_EQ(b.lead.received_ns, 123456789);
  EXPECT_TRUE(b.follow.untrusted);

  Grid g;
  g.seq = 9;
  g.cells_x = g.cells_y = 200;
  g.cell = {1, 40'000 - 1};
  g.count = {3, 255};
  encode(g, bytes);
  Grid h;
  decode(bytes.data(), bytes.size(), h);
  EXPECT_EQ(h.cell, g.cell);
  EXPECT_EQ(h.count, g.count);

  ModeChange m{1.5, 7, 2, 6, 18, "CONVOY", "PLANNER", "path_blocked"};
  encode(m, bytes);
  ModeChange n;
  decode(bytes.data(), bytes.size(), n);
  EXPECT_EQ(n.to_name, "PLANNER");
  EXPECT_EQ(n.reason_name, "path_blocked");
}

TEST(FieldLogRecords, AlignmentFollowsCdr) {
  // float64 after a bool sits at offset 8 from the header's end.
  NeighbourIn n;
  n.heard = true;
  n.t_sample = 2.0;
  std::vector<std::uint8_t> bytes;
  encode(n, bytes);
  double t = 0;
  std::memcpy(&t, bytes.data() + 4 + 8, 8);
  EXPECT_EQ(bytes[4], 1);
  EXPECT_EQ(t, 2.0);
}

TEST(FieldLogRecords, MalformedMessagesAreRefusedNamingTheField) {
  std::vector<std::uint8_t> bytes;
  encode(sample_period(1), bytes);
  Period p;
  bytes.resize(bytes.size() / 2);
  try {
    decode(bytes.data(), bytes.size(), p);
    FAIL() << "a half message decoded";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("field '"), std::string::npos) << e.what();
  }
  Grid g;
  g.cell = {1, 2, 3};
  g.count = {1, 1, 1};
  encode(g, bytes);
  // A sequence length of 2^31: refused, not allocated.
  std::vector<std::uint8_t> evil = bytes;
  for (std::size_t i = 4; i + 4 <= evil.size(); ++i) {
    std::uint32_t v;
    std::memcpy(&v, evil.data() + i, 4);
    if (v == 3 && i % 4 == 0) {  // the first sequence's length
      const std::uint32_t big = 0x80000000u;
      std::memcpy(evil.data() + i, &big, 4);
      break;
    }
  }
  Grid out;
  EXPECT_THROW(decode(evil.data(), evil.size(), out), DecodeError);
  std::vector<std::uint8_t> not_le = bytes;
  not_le[1] = 0x00;  // CDR_BE
  EXPECT_THROW(decode(not_le.data(), not_le.size(), out), DecodeError);
}

FieldLogOptions options(const fs::path& file) {
  FieldLogOptions o;
  o.path = file.string();
  o.run = {{"version", "test"}, {"truck_index", "2"}};
  o.config = {{"truck.yaml", "truck:\n  index: 2\n"}, {"controller.yaml", "gains: {}\n"}};
  return o;
}

TEST(FieldLogFile, WrittenRecordsReadBack) {
  const fs::path d = temp_dir("roundtrip");
  FieldLogWriter w;
  ASSERT_TRUE(w.open(options(d / "a.mcap"), 0)) << w.error();
  for (int k = 0; k < 100; ++k) {
    const Period p = sample_period(k);
    w.write(p, static_cast<std::uint64_t>(p.t_real_ns));
    if (k % 10 == 0) {
      ASSERT_TRUE(w.tick(k * 20'000'000LL));
    }
  }
  w.write(ModeChange{1.0, 5, 1, 2, 2, "WAIT_NEIGHBOURS", "CONVOY", "neighbours_up"}, 5);
  ASSERT_TRUE(w.close()) << w.error();
  const LogFile f = read_log((d / "a.mcap").string());
  EXPECT_TRUE(f.read.complete);
  EXPECT_FALSE(f.read.truncated);
  EXPECT_EQ(f.read.profile, "ros2");
  ASSERT_EQ(f.periods.size(), 100u);
  EXPECT_EQ(column_values(f.periods[42]), column_values(sample_period(42)));
  ASSERT_EQ(f.modes.size(), 1u);
  EXPECT_EQ(f.modes[0].to_name, "CONVOY");
  EXPECT_EQ(run_value(f, "truck_index"), "2");
  EXPECT_EQ(f.config.at("truck.yaml"), "truck:\n  index: 2\n");
  EXPECT_EQ(f.messages_by_topic.at(Period::kTopic), 100u);
  EXPECT_TRUE(f.foreign_schemas.empty());
  EXPECT_EQ(f.decode_errors, 0u);
  EXPECT_EQ(w.bytes(), fs::file_size(d / "a.mcap"));
}

TEST(FieldLogFile, ACutFileIsReadUpToItsCut) {
  const fs::path d = temp_dir("cut");
  FieldLogWriter w;
  ASSERT_TRUE(w.open(options(d / "a.mcap"), 0));
  for (int k = 0; k < 500; ++k) w.write(sample_period(k), 1000 + k);
  ASSERT_TRUE(w.close());
  std::ifstream in(d / "a.mcap", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t last = 0;
  for (const std::size_t cut : {all.size() / 3, all.size() / 2 + 7, all.size() - 100}) {
    {
      std::ofstream out(d / "cut.mcap", std::ios::binary | std::ios::trunc);
      out.write(all.data(), static_cast<std::streamsize>(cut));
    }
    const LogFile f = read_log((d / "cut.mcap").string());
    EXPECT_TRUE(f.read.truncated) << cut;
    EXPECT_FALSE(f.read.complete);
    EXPECT_FALSE(f.read.problem.empty());
    EXPECT_GT(f.periods.size(), last) << "a later cut reads more";
    last = f.periods.size();
    // Every record read is whole and in order.
    for (std::size_t k = 0; k < f.periods.size(); ++k) ASSERT_EQ(f.periods[k].period, k);
  }
  EXPECT_GE(last, 499u);  // cut inside the summary: every message is there
}

TEST(FieldLogFile, NotMcapIsAnErrorNamingTheFile) {
  const fs::path d = temp_dir("notmcap");
  { std::ofstream(d / "x.mcap") << "t,mode\n1,2\n"; }
  try {
    (void)read_log((d / "x.mcap").string());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.mcap"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not an MCAP file"), std::string::npos);
  }
}

TEST(FieldLogFile, RotatesBySizeAndTime) {
  const fs::path d = temp_dir("rotate");
  FieldLogOptions o = options(d / "r.mcap");
  o.rotate_bytes = 20'000;
  FieldLogWriter w;
  ASSERT_TRUE(w.open(o, 0));
  for (int k = 0; k < 400; ++k) {
    w.write(sample_period(k), 1000 + k);
    if (k % 10 == 9) {
      ASSERT_TRUE(w.tick(k));
    }
  }
  ASSERT_TRUE(w.close());
  ASSERT_GE(w.files().size(), 3u);
  EXPECT_EQ(w.files()[1], (d / "r.1.mcap").string());
  std::size_t total = 0;
  std::uint64_t bytes = 0;
  for (const auto& file : w.files()) {
    const LogFile f = read_log(file);
    EXPECT_TRUE(f.read.complete) << file;
    EXPECT_EQ(f.config.size(), 2u) << "every file carries the config: " << file;
    total += f.periods.size();
    bytes += fs::file_size(file);
  }
  EXPECT_EQ(total, 400u);
  EXPECT_EQ(bytes, w.bytes());

  FieldLogOptions t = options(d / "t.mcap");
  t.rotate_s = 1.0;
  FieldLogWriter wt;
  ASSERT_TRUE(wt.open(t, 0));
  for (int s = 0; s < 5; ++s) {
    wt.write(sample_period(s), 1000 + s);
    ASSERT_TRUE(wt.tick(static_cast<std::int64_t>(s) * 600'000'000));  // 0.6 s apart
  }
  ASSERT_TRUE(wt.close());
  EXPECT_EQ(wt.files().size(), 3u);  // rotated at 1.2 s and 2.4 s
}

TEST(FieldLogFile, AFullDiskStopsTheLogAndSaysSo) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  FieldLogWriter w;
  FieldLogOptions o;
  o.path = "/dev/full";
  EXPECT_FALSE(w.open(o, 0));
  EXPECT_TRUE(w.failed());
  EXPECT_NE(w.error().find("No space left"), std::string::npos) << w.error();
  w.write(sample_period(1), 1);  // nothing happens, nothing throws
  EXPECT_FALSE(w.tick(1));
  EXPECT_FALSE(w.close());
}

}  // namespace

namespace {

// A log whose Period schema is this build's with other comments reads; one with a field
// more does not, and says which channel.
TEST(FieldLogFile, SchemasAreComparedByTheirFieldsNotTheirComments) {
  const fs::path d = temp_dir("schemas");
  auto write_with = [&](const std::string& name, const std::string& schema) {
    McapWriter w;
    EXPECT_TRUE(w.open((d / name).string(), "ros2", "test"));
    const std::uint16_t s = w.add_schema(Period::kSchema, "ros2msg", schema);
    const std::uint16_t c = w.add_channel(s, Period::kTopic, "cdr");
    std::vector<std::uint8_t> bytes;
    encode(sample_period(7), bytes);
    w.add_message(c, 1, 1, bytes.data(), bytes.size());
    EXPECT_TRUE(w.close());
    return read_log((d / name).string());
  };
  std::string reworded = schema_text<Period>();
  for (std::size_t at = reworded.find("# ["); at != std::string::npos; at = reworded.find("# [", at + 1)) {
    reworded.insert(at + 2, "(old wording) ");
  }
  const LogFile same = write_with("reworded.mcap", reworded);
  ASSERT_EQ(same.periods.size(), 1u);
  EXPECT_TRUE(same.foreign_schemas.empty());
  EXPECT_EQ(same.periods[0].period, 7u);

  const LogFile other = write_with("other.mcap", schema_text<Period>() + "float64 extra  # [m] a field we do not have\n");
  EXPECT_TRUE(other.periods.empty());
  ASSERT_EQ(other.foreign_schemas.size(), 1u);
  EXPECT_EQ(other.foreign_schemas[0], Period::kTopic);
}

}  // namespace
