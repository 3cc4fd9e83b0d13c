// convoyd's field log read by the reference MCAP reader, @mcap/core (the TypeScript library
// Foxglove reads MCAP with), through tests/mcap_reader/read_mcap.mjs: a real run's file,
// and copies of it cut at random offsets. What the reference reader returns must be what
// our own reader (convoy-log's, fieldlog::read_log and read_mcap) returns for the same
// bytes. Label fieldlog. Skipped only when tests/mcap_reader/node_modules is absent
// (toolchain/setup.sh installs it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/fieldlog/field_log.hpp"
#include "convoy/fieldlog/log_file.hpp"
#include "convoy/fieldlog/mcap_reader.hpp"
#include "run_program.hpp"

namespace {

namespace fs = std::filesystem;
using convoy::fieldlog::LogFile;
using convoy::fieldlog::McapChannel;
using convoy::fieldlog::McapHandlers;
using convoy::fieldlog::McapReadResult;
using convoy::fieldlog::McapSchema;
using convoy::test::run_program;
using nlohmann::json;

const std::string kReaderDir = MCAP_READER_DIR;  // tests/mcap_reader in the source tree

bool reference_reader_installed() { return fs::exists(kReaderDir + "/node_modules/@mcap/core/package.json"); }

#define SKIP_WITHOUT_REFERENCE_READER()                                                                      \
  if (!reference_reader_installed())                                                                         \
  GTEST_SKIP() << kReaderDir << "/node_modules is absent: run toolchain/setup.sh (it runs npm ci there) to " \
                  "install the reference MCAP reader @mcap/core"

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("convoy_mcap_ref_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A real field log: convoyd on the mock HAL, no comms, for `seconds`.
fs::path make_log(const fs::path& dir, double seconds) {
  const fs::path file = dir / "convoyd.mcap";
  const auto r = run_program(CONVOYD_PATH, std::string("--config ") + CONVOY_CONFIG_DIR + "/truck.yaml --hal mock --comms off --profile " +
                                               std::to_string(seconds) + " --log " + file.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(file)) << r.err;
  return file;
}

std::string slurp_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What the reference reader said: its exit code and its JSON summary (read_mcap.mjs).
struct Reference {
  int exit_code = -1;
  json j;
  std::string err;
};

Reference reference(const fs::path& file, bool indexed = false) {
  const auto r = run_program(NODE_PATH, kReaderDir + "/read_mcap.mjs " + file.string() + (indexed ? " --indexed" : ""));
  Reference ref{r.exit_code, json(), r.err};
  ref.j = json::parse(r.out, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(ref.j.is_discarded()) << "read_mcap.mjs printed no JSON (exit " << r.exit_code << "): " << r.out << r.err;
  return ref;
}

// What our reader says about the same file: read_log for the messages, read_mcap's
// handlers for the schemas, channels and metadata records it met.
struct Ours {
  LogFile log;
  McapReadResult read;
  std::map<int, McapSchema> schemas;
  std::map<int, McapChannel> channels;
  std::vector<std::string> metadata;
};

Ours ours(const fs::path& file) {
  Ours o;
  o.log = convoy::fieldlog::read_log(file.string());
  McapHandlers h;
  h.schema = [&](const McapSchema& s) { o.schemas[s.id] = s; };
  h.channel = [&](const McapChannel& c) { o.channels[c.id] = c; };
  h.metadata = [&](const std::string& name, const std::map<std::string, std::string>&) { o.metadata.push_back(name); };
  o.read = convoy::fieldlog::read_mcap(file.string(), h);
  return o;
}

std::map<std::string, std::uint64_t> topic_counts(const json& by_topic) {
  std::map<std::string, std::uint64_t> m;
  for (const auto& [topic, n] : by_topic.items()) {
    if (n.get<std::uint64_t>() > 0) m[topic] = n.get<std::uint64_t>();
  }
  return m;
}

std::uint64_t total(const std::map<std::string, std::uint64_t>& m) {
  std::uint64_t n = 0;
  for (const auto& [topic, k] : m) n += k;
  return n;
}

// The file's records as the specification lays them out: after the 8-byte magic, each an
// opcode, a uint64 length and that many bytes, up to the Footer (0x02). Returns where
// each record ends, and its opcode.
struct Layout {
  std::vector<std::uint64_t> ends;
  std::vector<std::uint8_t> ops;
};

Layout layout(const std::string& bytes) {
  Layout l;
  std::uint64_t pos = 8;
  while (pos + 9 <= bytes.size()) {
    const auto op = static_cast<std::uint8_t>(bytes[pos]);
    std::uint64_t len = 0;
    std::memcpy(&len, bytes.data() + pos + 1, 8);
    if (len > bytes.size() - pos - 9) break;
    pos += 9 + len;
    l.ends.push_back(pos);
    l.ops.push_back(op);
    if (op == 0x02) break;
  }
  return l;
}

std::string describe(const json& j) {
  std::string s = std::to_string(j.at("recordCount").get<std::uint64_t>()) + " records (";
  bool first = true;
  for (const auto& [type, n] : j.at("records").items()) {
    s += (first ? "" : ", ") + type + " " + std::to_string(n.get<std::uint64_t>());
    first = false;
  }
  s += "), " + std::to_string(j.at("schemaCount").get<int>()) + " schemas, " +
       std::to_string(j.at("channelCount").get<int>()) + " channels, " +
       std::to_string(j.at("messageCount").get<std::uint64_t>()) + " messages:";
  for (const auto& [topic, n] : j.at("messagesByTopic").items()) s += " " + topic + " " + std::to_string(n.get<std::uint64_t>());
  return s;
}

TEST(McapReference, ReadsAWholeFileAsOurReaderDoes) {
  SKIP_WITHOUT_REFERENCE_READER();
  const fs::path dir = temp_dir("whole");
  const fs::path file = make_log(dir, 3.0);
  ASSERT_FALSE(HasFailure());
  const std::string bytes = slurp_bytes(file);
  const Ours o = ours(file);
  ASSERT_TRUE(o.read.complete) << o.read.problem;
  ASSERT_EQ(o.log.decode_errors, 0u) << o.log.first_decode_error;
  ASSERT_GT(total(o.log.messages_by_topic), 0u);

  const Reference ref = reference(file, /*indexed=*/true);
  ASSERT_EQ(ref.exit_code, 0) << ref.j.dump() << ref.err;
  const json& j = ref.j;
  std::cout << "reference reader (@mcap/core McapStreamReader) on " << bytes.size() << " bytes: " << describe(j) << "\n";

  // Every record parses: the reader returned as many as the file has, none unknown, and
  // it ended at the Footer and its magic with nothing left over.
  EXPECT_TRUE(j.at("ok").get<bool>()) << j.at("error");
  EXPECT_EQ(j.at("recordCount").get<std::size_t>(), layout(bytes).ends.size());
  EXPECT_TRUE(j.at("unknownOpcodes").empty()) << j.at("unknownOpcodes");
  EXPECT_TRUE(j.at("footer").get<bool>());
  EXPECT_TRUE(j.at("done").get<bool>());
  EXPECT_EQ(j.at("bytesConsumed").get<std::size_t>(), bytes.size());
  EXPECT_EQ(j.at("bytesRemaining").get<std::size_t>(), 0u);
  EXPECT_EQ(j.at("records").value("Header", 0), 1);
  EXPECT_EQ(j.at("records").value("DataEnd", 0), 1);
  EXPECT_EQ(j.at("records").value("Footer", 0), 1);
  EXPECT_EQ(j.at("header").at("profile"), o.read.profile);
  EXPECT_EQ(j.at("header").at("library"), o.read.library);

  // The same schemas and channels, id for id.
  EXPECT_EQ(j.at("schemaCount").get<std::size_t>(), o.schemas.size());
  EXPECT_EQ(j.at("schemaCount").get<std::size_t>(), convoy::fieldlog::kTopics);
  for (const auto& [id, s] : o.schemas) {
    const json& r = j.at("schemas").at(std::to_string(id));
    EXPECT_EQ(r.at("name"), s.name) << id;
    EXPECT_EQ(r.at("encoding"), s.encoding) << id;
    EXPECT_EQ(r.at("dataBytes").get<std::size_t>(), s.data.size()) << id;
  }
  EXPECT_EQ(j.at("channelCount").get<std::size_t>(), o.channels.size());
  for (const auto& [id, c] : o.channels) {
    const json& r = j.at("channels").at(std::to_string(id));
    EXPECT_EQ(r.at("topic"), c.topic) << id;
    EXPECT_EQ(r.at("schemaId").get<int>(), c.schema_id) << id;
    EXPECT_EQ(r.at("messageEncoding"), c.encoding) << id;
  }

  // The same messages per topic, and the same metadata records in the same order.
  EXPECT_EQ(topic_counts(j.at("messagesByTopic")), o.log.messages_by_topic);
  EXPECT_EQ(j.at("messageCount").get<std::uint64_t>(), total(o.log.messages_by_topic));
  EXPECT_EQ(j.at("records").value("Message", 0u), total(o.log.messages_by_topic));
  EXPECT_EQ(j.at("metadata").get<std::vector<std::string>>(), o.metadata);
  EXPECT_EQ(o.metadata, (std::vector<std::string>{convoy::fieldlog::kRunMetadata, convoy::fieldlog::kConfigMetadata}));

  // The indexed reader takes the summary section: the schemas and channels, and our
  // Statistics record agreeing with what both readers counted.
  const json& ix = j.at("indexed");
  ASSERT_TRUE(ix.at("ok").get<bool>()) << ix.at("error");
  EXPECT_EQ(ix.at("schemaCount").get<std::size_t>(), o.schemas.size());
  EXPECT_EQ(ix.at("channelCount").get<std::size_t>(), o.channels.size());
  ASSERT_TRUE(ix.at("statistics").is_object());
  const json& st = ix.at("statistics");
  EXPECT_EQ(st.at("messageCount").get<std::uint64_t>(), total(o.log.messages_by_topic));
  EXPECT_EQ(topic_counts(st.at("messagesByTopic")), o.log.messages_by_topic);
  EXPECT_EQ(st.at("schemaCount").get<std::size_t>(), o.schemas.size());
  EXPECT_EQ(st.at("channelCount").get<std::size_t>(), o.channels.size());
  EXPECT_EQ(st.at("metadataCount").get<std::size_t>(), o.metadata.size());
  EXPECT_EQ(st.at("chunkCount").get<int>(), 0);
  EXPECT_EQ(ix.at("chunkIndexes").get<int>(), 0);
  // The summary's Metadata Index leads the indexed reader to both metadata records.
  EXPECT_EQ(ix.at("metadataIndexes").get<std::size_t>(), o.metadata.size());
  EXPECT_EQ(ix.at("metadataRead").get<std::size_t>(), o.metadata.size());
  std::cout << "McapIndexedReader: summary read (" << ix.at("schemaCount") << " schemas, " << ix.at("channelCount")
            << " channels, statistics " << st.at("messageCount") << " messages, " << ix.at("metadataRead")
            << " metadata records); readMessages() returned " << ix.at("messagesRead")
            << ": the file has no chunk indexes, and messages outside chunks cannot be indexed\n";

  std::error_code ec;
  if (!HasFailure()) fs::remove_all(dir, ec);
}

TEST(McapReference, ReadsACutFileUpToTheCutAsOurReaderDoes) {
  SKIP_WITHOUT_REFERENCE_READER();
  const fs::path dir = temp_dir("cut");
  const fs::path file = make_log(dir, 3.0);
  ASSERT_FALSE(HasFailure());
  const std::string bytes = slurp_bytes(file);
  const Layout whole = layout(bytes);
  ASSERT_FALSE(whole.ends.empty());
  ASSERT_EQ(whole.ends.back(), bytes.size() - 8) << "the file ends with its Footer and the magic";

  // Seeded cuts: CONVOY_MCAP_CUT_SEED repeats a run's (on a file with the same layout).
  std::uint64_t seed = std::random_device{}();
  if (const char* s = std::getenv("CONVOY_MCAP_CUT_SEED")) seed = std::strtoull(s, nullptr, 10);
  std::cout << "cut seed " << seed << " (CONVOY_MCAP_CUT_SEED=" << seed << " repeats it)\n";
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> anywhere(8, bytes.size() - 1);
  std::vector<std::size_t> cuts;
  for (int k = 0; k < 12; ++k) cuts.push_back(anywhere(rng));
  // And the places a writer killed between two writes leaves: right after the magic, in
  // the Header, on a record boundary, one byte into the next record, inside the Footer,
  // after the Footer, inside the closing magic.
  const std::size_t mid = whole.ends.size() / 2;
  cuts.insert(cuts.end(), {8, 12, static_cast<std::size_t>(whole.ends[mid]), static_cast<std::size_t>(whole.ends[mid] + 1),
                           bytes.size() - 20, bytes.size() - 8, bytes.size() - 3});
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());

  std::uint64_t last_messages = 0;
  for (const std::size_t cut : cuts) {
    SCOPED_TRACE("cut at byte " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
    const fs::path cut_file = dir / ("cut_" + std::to_string(cut) + ".mcap");
    {
      std::ofstream out(cut_file, std::ios::binary | std::ios::trunc);
      out.write(bytes.data(), static_cast<std::streamsize>(cut));
    }
    // Where the last whole record before the cut ends, and how many records are whole.
    std::size_t whole_records = 0;
    std::uint64_t consumed = 8;
    for (std::size_t k = 0; k < whole.ends.size() && whole.ends[k] <= cut; ++k) {
      consumed = whole.ends[k];
      if (whole.ops[k] != 0x02) ++whole_records;  // the Footer is returned only with its magic
    }

    const Reference ref = reference(cut_file);
    ASSERT_EQ(ref.exit_code, 0) << "the reference reader threw on a cut file: " << ref.j.dump() << ref.err;
    const json& j = ref.j;
    EXPECT_TRUE(j.at("ok").get<bool>()) << j.at("error");
    // Everything before the cut as whole records, the tail left over as incomplete.
    EXPECT_FALSE(j.at("done").get<bool>());
    EXPECT_FALSE(j.at("footer").get<bool>());
    EXPECT_EQ(j.at("bytesConsumed").get<std::uint64_t>(), consumed);
    EXPECT_EQ(j.at("bytesRemaining").get<std::uint64_t>(), cut - consumed);
    EXPECT_EQ(j.at("recordCount").get<std::size_t>(), whole_records);
    EXPECT_TRUE(j.at("unknownOpcodes").empty());

    const Ours o = ours(cut_file);
    EXPECT_FALSE(o.read.complete);
    EXPECT_TRUE(o.read.truncated) << "a cut file says it was cut";
    EXPECT_EQ(o.log.decode_errors, 0u) << o.log.first_decode_error;
    EXPECT_EQ(topic_counts(j.at("messagesByTopic")), o.log.messages_by_topic);
    const std::uint64_t n = j.at("messageCount").get<std::uint64_t>();
    EXPECT_EQ(n, total(o.log.messages_by_topic));
    EXPECT_GE(n, last_messages) << "a later cut returns no fewer messages";
    last_messages = n;
    std::cout << "  cut " << cut << ": " << j.at("recordCount") << " records, " << n << " messages, "
              << j.at("bytesRemaining") << " bytes of an incomplete record left over\n";
    if (!HasFailure()) fs::remove(cut_file);
  }
  std::error_code ec;
  if (!HasFailure()) fs::remove_all(dir, ec);
}

}  // namespace
