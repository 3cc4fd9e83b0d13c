#include "convoy/fieldlog/mcap_reader.hpp"

#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace convoy::fieldlog {

namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

struct Malformed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads one record's content; every read is bounds-checked against the record.
struct In {
  const std::uint8_t* p;
  std::size_t n, pos = 0;
  void need(std::size_t k) const {
    if (pos + k > n) throw Malformed("record shorter than its fields");
  }
  template <class T>
  T num() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  std::string str() {
    const auto len = num<std::uint32_t>();
    need(len);
    std::string s(reinterpret_cast<const char*>(p + pos), len);
    pos += len;
    return s;
  }
  std::map<std::string, std::string> map() {
    const auto len = num<std::uint32_t>();
    need(len);
    const std::size_t end = pos + len;
    std::map<std::string, std::string> m;
    while (pos < end) {
      std::string k = str();
      m[k] = str();
    }
    if (pos != end) throw Malformed("map longer than its length");
    return m;
  }
};

}  // namespace

McapReadResult read_mcap(const std::string& path, const McapHandlers& h) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  const std::vector<std::uint8_t> d((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  McapReadResult r;
  r.bytes = d.size();
  if (d.size() < 8 || std::memcmp(d.data(), kMagic, 8) != 0) {
    throw std::runtime_error(path + ": not an MCAP file (no magic at its start)");
  }
  std::size_t pos = 8;
  bool footer = false;
  bool data_end = false;  // the summary after Data End repeats the schemas and channels: not handed over twice
  while (pos < d.size()) {
    if (footer) {
      const std::size_t rest = d.size() - pos;
      r.complete = rest == 8 && std::memcmp(d.data() + pos, kMagic, 8) == 0;
      if (!r.complete && rest < 8 && std::memcmp(d.data() + pos, kMagic, rest) == 0) {
        r.truncated = true;
        r.problem = "cut inside the closing magic (the Footer is whole)";
      } else if (!r.complete) {
        r.problem = "bytes after the footer are not the closing magic";
      }
      return r;
    }
    if (d.size() - pos < 9) {
      r.truncated = true;
      r.problem = "cut inside a record's opcode and length at byte " + std::to_string(pos);
      return r;
    }
    const std::uint8_t op = d[pos];
    std::uint64_t len = 0;
    std::memcpy(&len, d.data() + pos + 1, 8);
    if (len > d.size() - pos - 9) {
      r.truncated = true;
      r.problem = "cut inside a record (opcode " + std::to_string(op) + ") at byte " + std::to_string(pos);
      return r;
    }
    In in{d.data() + pos + 9, static_cast<std::size_t>(len)};
    try {
      switch (op) {
        case 0x01:  // Header
          r.profile = in.str();
          r.library = in.str();
          break;
        case 0x02:  // Footer
          footer = true;
          break;
        case 0x03: {  // Schema
          McapSchema s;
          s.id = in.num<std::uint16_t>();
          s.name = in.str();
          s.encoding = in.str();
          s.data = in.str();
          if (h.schema && !data_end) h.schema(s);
          break;
        }
        case 0x04: {  // Channel
          McapChannel c;
          c.id = in.num<std::uint16_t>();
          c.schema_id = in.num<std::uint16_t>();
          c.topic = in.str();
          c.encoding = in.str();
          c.metadata = in.map();
          if (h.channel && !data_end) h.channel(c);
          break;
        }
        case 0x05: {  // Message
          McapMessage m;
          m.channel = in.num<std::uint16_t>();
          m.sequence = in.num<std::uint32_t>();
          m.log_time = in.num<std::uint64_t>();
          m.publish_time = in.num<std::uint64_t>();
          m.data = in.p + in.pos;
          m.size = in.n - in.pos;
          if (h.message) h.message(m);
          break;
        }
        case 0x0F:  // Data End
          data_end = true;
          break;
        case 0x06:  // Chunk: not read
          ++r.chunks;
          break;
        case 0x0C: {  // Metadata
          const std::string name = in.str();
          const auto values = in.map();
          if (h.metadata) h.metadata(name, values);
          break;
        }
        default:  // indexes, statistics, data end, attachments: nothing a field log needs
          break;
      }
    } catch (const Malformed& e) {
      r.problem = std::string(e.what()) + " (opcode " + std::to_string(op) + " at byte " + std::to_string(pos) + ")";
      return r;
    }
    ++r.records;
    pos += 9 + static_cast<std::size_t>(len);
  }
  r.truncated = true;
  r.problem = footer ? "cut before the closing magic (the Footer is whole)"
                     : "no footer: the file was not closed (cut after its last complete record)";
  return r;
}

}  // namespace convoy::fieldlog
