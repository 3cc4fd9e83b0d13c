#pragma once
// The field log as convoyd writes it and convoy-log reads it: one MCAP file (or a
// sequence of them, rotated by size and time) holding the record types of records.hpp,
// each on its own channel, ros2msg schemas and CDR messages (what Foxglove decodes), and
// at the start of every file the run's metadata and the truck's config files.
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "convoy/fieldlog/cdr.hpp"
#include "convoy/fieldlog/mcap_writer.hpp"
#include "convoy/fieldlog/records.hpp"

namespace convoy::fieldlog {

// The record types, in channel order.
enum class Topic : std::uint8_t { kPeriod, kMode, kNeighbourRx, kStation, kMission, kGrid, kProfile, kCounters, kCan };
inline constexpr std::size_t kTopics = 9;

template <class R>
constexpr Topic topic_of() {
  if constexpr (std::is_same_v<R, Period>) return Topic::kPeriod;
  else if constexpr (std::is_same_v<R, ModeChange>) return Topic::kMode;
  else if constexpr (std::is_same_v<R, NeighbourRx>) return Topic::kNeighbourRx;
  else if constexpr (std::is_same_v<R, StationCommand>) return Topic::kStation;
  else if constexpr (std::is_same_v<R, Mission>) return Topic::kMission;
  else if constexpr (std::is_same_v<R, Grid>) return Topic::kGrid;
  else if constexpr (std::is_same_v<R, Profile>) return Topic::kProfile;
  else if constexpr (std::is_same_v<R, Counters>) return Topic::kCounters;
  else if constexpr (std::is_same_v<R, CanFrame>) return Topic::kCan;
  else static_assert(sizeof(R) == 0, "not a log record");
}

// Metadata record names.
inline constexpr const char* kRunMetadata = "convoy.run";        // version, truck, convoy, start time, ...
inline constexpr const char* kConfigMetadata = "convoy.config";  // file name -> its text

struct FieldLogOptions {
  std::string path;                 // the first file; rotation adds .1, .2, ... before .mcap
  double rotate_s = 0.0;            // start a new file after this long [s]; 0: never
  std::uint64_t rotate_bytes = 0;   // ...or once a file is this large [bytes]; 0: never
  double sync_s = 1.0;              // fdatasync at least this often [s]
  std::map<std::string, std::string> run;     // kRunMetadata
  std::map<std::string, std::string> config;  // kConfigMetadata
};

// The n-th file of a rotated log (n = 0: the path itself).
[[nodiscard]] std::string segment_path(const std::string& path, int n);

class FieldLogWriter {
 public:
  // Opens the first file. False with error() set (the caller refuses to start: a log
  // asked for and not writable is a start-up error).
  bool open(const FieldLogOptions& o, std::int64_t now_mono_ns);

  template <class R>
  void write(const R& r, std::uint64_t log_time_ns) {
    if (!w_ || w_->failed()) return;
    encode(r, scratch_);
    w_->add_message(channel_[static_cast<std::size_t>(topic_of<R>())], log_time_ns, log_time_ns, scratch_.data(),
                   scratch_.size());
    ++messages_;
  }

  // Once per logger period: hands the records to the kernel, syncs every sync_s, rotates
  // when due. False once the log has failed (it then stays failed: stop logging, keep driving).
  bool tick(std::int64_t now_mono_ns);
  bool close();

  [[nodiscard]] bool failed() const { return failed_; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::uint64_t messages() const { return messages_; }
  [[nodiscard]] std::uint64_t bytes() const { return bytes_done_ + (w_ ? w_->bytes() : 0); }
  [[nodiscard]] const std::vector<std::string>& files() const { return files_; }

 private:
  bool start_file(std::int64_t now_mono_ns);
  bool finish_file();

  FieldLogOptions o_;
  std::unique_ptr<McapWriter> w_;  // the open file; null before open and after close
  std::array<std::uint16_t, kTopics> channel_{};
  std::vector<std::uint8_t> scratch_;
  std::vector<std::string> files_;
  std::int64_t file_start_ns_ = 0, last_sync_ns_ = 0;
  std::uint64_t messages_ = 0, bytes_done_ = 0;
  bool failed_ = false;
  std::string error_;
};

}  // namespace convoy::fieldlog
