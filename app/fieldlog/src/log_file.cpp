#include "convoy/fieldlog/log_file.hpp"

#include <functional>

#include "convoy/fieldlog/cdr.hpp"
#include "convoy/fieldlog/field_log.hpp"

namespace convoy::fieldlog {

namespace {

// Our decoder for a topic, if the channel's schema is this build's.
using Decode = std::function<void(const McapMessage&)>;

// A schema's fields alone: each line's type and name, without its comment (units and
// meanings may be reworded between builds; the bytes are the same).
std::string fields_of(const std::string& schema) {
  std::string out;
  std::size_t at = 0;
  while (at < schema.size()) {
    std::size_t end = schema.find('\n', at);
    if (end == std::string::npos) end = schema.size();
    std::string line = schema.substr(at, end - at);
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    while (!line.empty() && (line.back() == ' ' || line.back() == '\t' || line.back() == '\r')) line.pop_back();
    if (!line.empty()) out += line + '\n';
    at = end + 1;
  }
  return out;
}

template <class R>
void add(std::map<std::string, std::pair<std::string, Decode>>& m, std::vector<R>& out, LogFile& f) {
  m[R::kTopic] = {fields_of(schema_text<R>()), [&out, &f](const McapMessage& msg) {
                    R r{};
                    try {
                      decode(msg.data, msg.size, r);
                      out.push_back(std::move(r));
                    } catch (const DecodeError& e) {
                      if (f.decode_errors++ == 0) {
                        f.first_decode_error = std::string(R::kTopic) + " message " + std::to_string(msg.sequence) +
                                               ": " + e.what();
                      }
                    }
                  }};
}

}  // namespace

LogFile read_log(const std::string& path) {
  LogFile f;
  f.path = path;
  std::map<std::string, std::pair<std::string, Decode>> ours;
  add(ours, f.periods, f);
  add(ours, f.modes, f);
  add(ours, f.rx, f);
  add(ours, f.station, f);
  add(ours, f.missions, f);
  add(ours, f.grids, f);
  add(ours, f.profiles, f);
  add(ours, f.counters, f);
  add(ours, f.can, f);

  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, std::pair<std::string, const Decode*>> channels;  // id -> topic, decoder or null
  McapHandlers h;
  h.schema = [&](const McapSchema& s) { schemas[s.id] = s; };
  h.channel = [&](const McapChannel& c) {
    const Decode* d = nullptr;
    const auto it = ours.find(c.topic);
    const auto sc = schemas.find(c.schema_id);
    if (it != ours.end()) {
      if (sc != schemas.end() && sc->second.encoding == "ros2msg" && c.encoding == "cdr" &&
          fields_of(sc->second.data) == it->second.first) {
        d = &it->second.second;
      } else {
        f.foreign_schemas.push_back(c.topic);
      }
    }
    channels[c.id] = {c.topic, d};
  };
  h.metadata = [&](const std::string& name, const std::map<std::string, std::string>& v) {
    if (name == kRunMetadata && f.run.empty()) f.run = v;
    if (name == kConfigMetadata && f.config.empty()) f.config = v;
  };
  h.message = [&](const McapMessage& m) {
    const auto it = channels.find(m.channel);
    if (it == channels.end()) {
      ++f.messages_by_topic["(no channel)"];
      return;
    }
    ++f.messages_by_topic[it->second.first];
    if (it->second.second) (*it->second.second)(m);
  };
  f.read = read_mcap(path, h);
  return f;
}

std::string run_value(const LogFile& f, const std::string& key, const std::string& fallback) {
  const auto it = f.run.find(key);
  return it == f.run.end() ? fallback : it->second;
}

}  // namespace convoy::fieldlog
