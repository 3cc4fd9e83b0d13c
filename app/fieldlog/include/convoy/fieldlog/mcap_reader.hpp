#pragma once
// Reads an MCAP file record by record, as the specification's streaming readers do: a
// file cut anywhere is read up to its last complete record and says it was cut. Chunks
// are not read (convoyd writes none); a chunked file is read for its other records and
// says so.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace convoy::fieldlog {

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};
struct McapChannel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, encoding;
  std::map<std::string, std::string> metadata;
};
struct McapMessage {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct McapHandlers {
  std::function<void(const McapSchema&)> schema;
  std::function<void(const McapChannel&)> channel;
  std::function<void(const std::string& name, const std::map<std::string, std::string>&)> metadata;
  std::function<void(const McapMessage&)> message;
};

struct McapReadResult {
  bool complete = false;   // the footer and the closing magic are there: closed properly
  bool truncated = false;  // the file ends inside a record (or before the footer)
  std::uint64_t bytes = 0, records = 0, chunks = 0;
  std::string library, profile;
  std::string problem;  // why reading stopped early, if it did
};

// Reads `path`. Throws std::runtime_error when the file cannot be read or is not MCAP.
McapReadResult read_mcap(const std::string& path, const McapHandlers& h);

}  // namespace convoy::fieldlog
