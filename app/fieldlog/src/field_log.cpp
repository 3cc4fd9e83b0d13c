#include "convoy/fieldlog/field_log.hpp"

namespace convoy::fieldlog {

namespace {

struct ChannelDef {
  const char* topic;
  const char* schema;
  std::string text;
};

template <class R>
ChannelDef def() {
  return {R::kTopic, R::kSchema, schema_text<R>()};
}

std::array<ChannelDef, kTopics> channel_defs() {
  return {def<Period>(), def<ModeChange>(), def<NeighbourRx>(), def<StationCommand>(), def<Mission>(),
          def<Grid>(),   def<Profile>(),    def<Counters>(),    def<CanFrame>()};
}

}  // namespace

std::string segment_path(const std::string& path, int n) {
  if (n == 0) return path;
  const std::string ext = ".mcap";
  const bool has_ext = path.size() > ext.size() && path.compare(path.size() - ext.size(), ext.size(), ext) == 0;
  const std::string stem = has_ext ? path.substr(0, path.size() - ext.size()) : path;
  return stem + "." + std::to_string(n) + ext;
}

bool FieldLogWriter::open(const FieldLogOptions& o, std::int64_t now_mono_ns) {
  o_ = o;
  scratch_.reserve(64 * 1024);
  return start_file(now_mono_ns);
}

bool FieldLogWriter::finish_file() {
  if (!w_) return !failed_;
  const bool ok = w_->close();
  bytes_done_ += w_->bytes();
  if (!ok && !failed_) {
    failed_ = true;
    error_ = w_->error();
  }
  w_.reset();
  return !failed_;
}

bool FieldLogWriter::start_file(std::int64_t now_mono_ns) {
  if (!finish_file()) return false;
  const int n = static_cast<int>(files_.size());
  const std::string path = segment_path(o_.path, n);
  w_ = std::make_unique<McapWriter>();
  if (!w_->open(path, "ros2", "convoy fieldlog")) {
    failed_ = true;
    error_ = w_->error();
    w_.reset();
    return false;
  }
  files_.push_back(path);
  const auto defs = channel_defs();
  for (std::size_t i = 0; i < kTopics; ++i) {
    const std::uint16_t schema = w_->add_schema(defs[i].schema, "ros2msg", defs[i].text);
    // The ros2 profile's one required channel key; empty: the default QoS (rosbag2's reading).
    channel_[i] = w_->add_channel(schema, defs[i].topic, "cdr", {{"offered_qos_profiles", ""}});
  }
  auto run = o_.run;
  run["segment"] = std::to_string(n);
  w_->add_metadata(kRunMetadata, run);
  w_->add_metadata(kConfigMetadata, o_.config);
  file_start_ns_ = now_mono_ns;
  last_sync_ns_ = now_mono_ns;
  if (!w_->sync()) {
    failed_ = true;
    error_ = w_->error();
    return false;
  }
  return true;
}

bool FieldLogWriter::tick(std::int64_t now_mono_ns) {
  if (failed_ || !w_) return false;
  bool ok = true;
  if (now_mono_ns - last_sync_ns_ >= static_cast<std::int64_t>(o_.sync_s * 1e9)) {
    ok = w_->sync();
    last_sync_ns_ = now_mono_ns;
  } else {
    ok = w_->flush();
  }
  if (!ok) {
    failed_ = true;
    error_ = w_->error();
    return false;
  }
  const bool by_time = o_.rotate_s > 0.0 && now_mono_ns - file_start_ns_ >= static_cast<std::int64_t>(o_.rotate_s * 1e9);
  const bool by_size = o_.rotate_bytes > 0 && w_->bytes() >= o_.rotate_bytes;
  if (by_time || by_size) return start_file(now_mono_ns);
  return true;
}

bool FieldLogWriter::close() { return finish_file(); }

}  // namespace convoy::fieldlog
