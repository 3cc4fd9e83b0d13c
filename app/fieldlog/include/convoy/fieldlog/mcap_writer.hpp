#pragma once
// A small MCAP writer after the published specification (https://mcap.dev/spec, format
// version 0): no Debian package writes MCAP. It writes what a field log needs and no
// more: Header, Schema, Channel, Metadata and Message records in one unchunked data
// section, then at close Data End, a summary (schemas, channels, statistics, with its
// summary offsets, metadata index) and the Footer.
//
// Unchunked on purpose: every record is complete where it lies, so a file cut anywhere
// (SIGKILL, power cut, full disk) is read up to its last complete record by any MCAP
// reader, and what the writer has handed to the kernel is never lost to a half-written
// chunk. CRCs are written as 0, the specification's "not available".
//
// Records go into a memory buffer; flush() hands it to the kernel with write(2), sync()
// adds fdatasync(2) for a power cut. The first failed write stops the writer for good:
// error() says why, every later call does nothing (the truck keeps driving).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace convoy::fieldlog {

class McapWriter {
 public:
  McapWriter() = default;
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;
  ~McapWriter();

  // Creates (truncates) `path` and writes the magic and the Header. False with error() set.
  bool open(const std::string& path, const std::string& profile, const std::string& library);
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& values);
  void add_message(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                   const std::uint8_t* data, std::size_t size);

  // Hands the buffered records to the kernel. False once the writer has failed.
  bool flush();
  // flush() and fdatasync: what it wrote survives a power cut.
  bool sync();
  // Writes the summary and footer, closes. False if anything failed on the way.
  bool close();

  [[nodiscard]] bool failed() const { return failed_; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::uint64_t bytes() const { return offset_ + buf_.size(); }  // file size once flushed
  [[nodiscard]] std::uint64_t messages() const { return message_count_; }
  [[nodiscard]] std::size_t buffered() const { return buf_.size(); }

 private:
  struct Schema {
    std::uint16_t id;
    std::string name, encoding, data;
  };
  struct Channel {
    std::uint16_t id, schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
  };
  void record_schema(const Schema& s);
  void record_channel(const Channel& c);
  void fail(const std::string& what, int err);

  int fd_ = -1;
  std::string path_;
  std::vector<std::uint8_t> buf_;
  std::uint64_t offset_ = 0;  // bytes already written to the file
  bool failed_ = false;
  std::string error_;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0, start_ns_ = 0, end_ns_ = 0;
  std::uint32_t metadata_count_ = 0;
  struct MetadataAt {
    std::uint64_t offset, length;
    std::string name;
  };
  std::vector<MetadataAt> metadata_index_;  // for the summary's Metadata Index records
};

}  // namespace convoy::fieldlog
