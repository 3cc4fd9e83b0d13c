#pragma once
// A field log read back into its typed records (convoy-log's input). Decoded with the
// same definitions convoyd wrote them with (records.hpp); a channel whose schema's fields
// (types and names, in order; comments aside) are not this build's is not decoded but
// named in `foreign_schemas`, since reading another definition's bytes with ours would be
// wrong without a word.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "convoy/fieldlog/mcap_reader.hpp"
#include "convoy/fieldlog/records.hpp"

namespace convoy::fieldlog {

struct LogFile {
  std::string path;
  McapReadResult read;  // complete / truncated / problem
  std::map<std::string, std::string> run;     // kRunMetadata (of the file's first)
  std::map<std::string, std::string> config;  // kConfigMetadata: file name -> text
  std::vector<Period> periods;
  std::vector<ModeChange> modes;
  std::vector<NeighbourRx> rx;
  std::vector<StationCommand> station;
  std::vector<Mission> missions;
  std::vector<Grid> grids;
  std::vector<Profile> profiles;
  std::vector<Counters> counters;
  std::vector<CanFrame> can;
  std::map<std::string, std::uint64_t> messages_by_topic;  // every channel, ours or not
  std::vector<std::string> foreign_schemas;  // topics whose schema is not this build's: not decoded
  std::uint64_t decode_errors = 0;
  std::string first_decode_error;
};

// Reads one file. Throws std::runtime_error when it cannot be read or is not MCAP; a cut
// file is read up to its cut (read.truncated).
[[nodiscard]] LogFile read_log(const std::string& path);

// The run's metadata value, or `fallback`.
[[nodiscard]] std::string run_value(const LogFile& f, const std::string& key, const std::string& fallback = "");

}  // namespace convoy::fieldlog
