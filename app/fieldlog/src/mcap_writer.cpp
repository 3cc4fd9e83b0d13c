#include "convoy/fieldlog/mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace convoy::fieldlog {

namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian primitives and the specification's string, bytes and map forms.
struct Out {
  std::vector<std::uint8_t>& b;
  template <class T>
  void num(T v) {
    const std::size_t at = b.size();
    b.resize(at + sizeof(T));
    std::memcpy(b.data() + at, &v, sizeof(T));  // little-endian hosts
  }
  void str(const std::string& s) {
    num(static_cast<std::uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  void map(const std::map<std::string, std::string>& m) {
    std::uint32_t len = 0;
    for (const auto& [k, v] : m) len += 8 + static_cast<std::uint32_t>(k.size() + v.size());
    num(len);
    for (const auto& [k, v] : m) {
      str(k);
      str(v);
    }
  }
  // Opens a record; returns where its length goes, closed by end().
  std::size_t begin(std::uint8_t op) {
    b.push_back(op);
    const std::size_t at = b.size();
    num(std::uint64_t{0});
    return at;
  }
  void end(std::size_t at) {
    const std::uint64_t len = b.size() - at - 8;
    std::memcpy(b.data() + at, &len, 8);
  }
};

}  // namespace

McapWriter::~McapWriter() {
  if (fd_ >= 0) (void)close();
}

void McapWriter::fail(const std::string& what, int err) {
  if (failed_) return;
  failed_ = true;
  error_ = path_ + ": " + what + " (" + std::strerror(err) + ")";
  buf_.clear();
}

bool McapWriter::open(const std::string& path, const std::string& profile, const std::string& library) {
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    fail("cannot create the log file", errno);
    return false;
  }
  buf_.reserve(1 << 20);
  buf_.insert(buf_.end(), kMagic, kMagic + 8);
  Out o{buf_};
  const std::size_t at = o.begin(kHeader);
  o.str(profile);
  o.str(library);
  o.end(at);
  return flush();
}

void McapWriter::record_schema(const Schema& s) {
  Out o{buf_};
  const std::size_t at = o.begin(kSchema);
  o.num(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);  // bytes: uint32 length + data, the same form
  o.end(at);
}

void McapWriter::record_channel(const Channel& c) {
  Out o{buf_};
  const std::size_t at = o.begin(kChannel);
  o.num(c.id);
  o.num(c.schema_id);
  o.str(c.topic);
  o.str(c.encoding);
  o.map(c.metadata);
  o.end(at);
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);  // 0 is "no schema"
  schemas_.push_back({id, name, encoding, data});
  if (!failed_) record_schema(schemas_.back());
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  const auto id = static_cast<std::uint16_t>(channels_.size());
  channels_.push_back({id, schema_id, topic, message_encoding, metadata});
  channel_counts_[id] = 0;
  if (!failed_) record_channel(channels_.back());
  return id;
}

void McapWriter::add_metadata(const std::string& name, const std::map<std::string, std::string>& values) {
  if (failed_) return;
  const std::uint64_t at_file = bytes();
  Out o{buf_};
  const std::size_t at = o.begin(kMetadata);
  o.str(name);
  o.map(values);
  o.end(at);
  ++metadata_count_;
  metadata_index_.push_back({at_file, bytes() - at_file, name});
}

void McapWriter::add_message(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                             const std::uint8_t* data, std::size_t size) {
  if (failed_) return;
  Out o{buf_};
  const std::size_t at = o.begin(kMessage);
  auto& count = channel_counts_[channel_id];
  o.num(channel_id);
  o.num(static_cast<std::uint32_t>(count));  // sequence: per channel
  o.num(log_time_ns);
  o.num(publish_time_ns);
  buf_.insert(buf_.end(), data, data + size);
  o.end(at);
  ++count;
  if (message_count_ == 0 || log_time_ns < start_ns_) start_ns_ = log_time_ns;
  if (log_time_ns > end_ns_) end_ns_ = log_time_ns;
  ++message_count_;
}

bool McapWriter::flush() {
  if (failed_ || fd_ < 0) return false;
  std::size_t done = 0;
  while (done < buf_.size()) {
    const ssize_t n = ::write(fd_, buf_.data() + done, buf_.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed", errno);
      return false;
    }
    done += static_cast<std::size_t>(n);
    offset_ += static_cast<std::uint64_t>(n);
  }
  buf_.clear();
  return true;
}

bool McapWriter::sync() {
  if (!flush()) return false;
  if (::fdatasync(fd_) != 0 && errno != EINVAL && errno != EROFS) {
    fail("fdatasync failed", errno);
    return false;
  }
  return true;
}

bool McapWriter::close() {
  if (fd_ < 0) return !failed_;
  if (!failed_) {
    Out o{buf_};
    std::size_t at = o.begin(kDataEnd);
    o.num(std::uint32_t{0});  // data section CRC: not available
    o.end(at);
    const std::uint64_t summary_start = bytes();
    const std::uint64_t schema_start = bytes();
    for (const auto& s : schemas_) record_schema(s);
    const std::uint64_t channel_start = bytes();
    for (const auto& c : channels_) record_channel(c);
    const std::uint64_t stats_start = bytes();
    at = o.begin(kStatistics);
    o.num(message_count_);
    o.num(static_cast<std::uint16_t>(schemas_.size()));
    o.num(static_cast<std::uint32_t>(channels_.size()));
    o.num(std::uint32_t{0});  // attachments
    o.num(metadata_count_);
    o.num(std::uint32_t{0});  // chunks
    o.num(start_ns_);
    o.num(end_ns_);
    o.num(static_cast<std::uint32_t>(channel_counts_.size() * 10));
    for (const auto& [id, n] : channel_counts_) {
      o.num(id);
      o.num(n);
    }
    o.end(at);
    const std::uint64_t metadata_index_start = bytes();
    for (const auto& m : metadata_index_) {
      const std::size_t a = o.begin(kMetadataIndex);
      o.num(m.offset);
      o.num(m.length);
      o.str(m.name);
      o.end(a);
    }
    const std::uint64_t offsets_start = bytes();
    auto offset = [&](std::uint8_t op, std::uint64_t start, std::uint64_t end) {
      if (end == start) return;
      const std::size_t a = o.begin(kSummaryOffset);
      o.num(op);
      o.num(start);
      o.num(end - start);
      o.end(a);
    };
    offset(kSchema, schema_start, channel_start);
    offset(kChannel, channel_start, stats_start);
    offset(kStatistics, stats_start, metadata_index_start);
    offset(kMetadataIndex, metadata_index_start, offsets_start);
    at = o.begin(kFooter);
    o.num(summary_start);
    o.num(offsets_start);
    o.num(std::uint32_t{0});  // summary CRC: not available
    o.end(at);
    buf_.insert(buf_.end(), kMagic, kMagic + 8);
    (void)sync();
  }
  if (::close(fd_) != 0 && !failed_) fail("close failed", errno);
  fd_ = -1;
  return !failed_;
}

}  // namespace convoy::fieldlog
