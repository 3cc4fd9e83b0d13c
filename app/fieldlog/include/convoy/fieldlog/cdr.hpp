#pragma once
// The visitors over a record's one definition (records.hpp):
//   schema_text<R>()       its ros2msg definition, a field per line with unit and meaning
//   encode(record, out)    CDR, little endian (ROS 2's and Foxglove's "cdr" encoding)
//   decode(bytes, record)  the same back; DecodeError on a short or malformed message
//   columns<R>() / values  flat names and numbers for CSV and JSON (convoy-log export)
//
// CDR (OMG CDR as ROS 2 writes it): a 4-byte encapsulation header {0, 1, 0, 0} (CDR_LE),
// then each field in order, aligned to its own size (8 at most) counted from the end of
// the header; fixed arrays without a length, sequences and strings with a uint32 length
// first (a string's counts its terminating NUL).
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace convoy::fieldlog {

struct DecodeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

namespace detail {

template <class T>
constexpr const char* ros_type() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_same_v<T, std::uint8_t>) return "uint8";
  else if constexpr (std::is_same_v<T, std::int32_t>) return "int32";
  else if constexpr (std::is_same_v<T, std::uint32_t>) return "uint32";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "int64";
  else if constexpr (std::is_same_v<T, std::uint64_t>) return "uint64";
  else if constexpr (std::is_same_v<T, double>) return "float64";
  else static_assert(sizeof(T) == 0, "a field type the log does not know");
}

template <class T>
struct is_std_array : std::false_type {};
template <class T, std::size_t N>
struct is_std_array<std::array<T, N>> : std::true_type {};
template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};

// Group names prefix their fields: lead_px, follow_px.
struct Prefixed {
  std::string prefix;
  template <class Sub, class Self>
  void enter(Self& self, const char* name, Sub& sub) {
    const std::size_t keep = prefix.size();
    prefix += name;
    prefix += '_';
    sub.visit(self);
    prefix.resize(keep);
  }
};

}  // namespace detail

// --- schema -----------------------------------------------------------------------------

class SchemaWriter : public detail::Prefixed {
 public:
  template <class T>
  void operator()(const char* name, T& /*value*/, const char* unit, const char* doc) {
    if constexpr (std::is_same_v<T, std::string>) {
      line("string", name, unit, doc);
    } else if constexpr (detail::is_std_array<T>::value) {
      line(std::string(detail::ros_type<typename T::value_type>()) + "[" + std::to_string(std::tuple_size_v<T>) + "]",
           name, unit, doc);
    } else if constexpr (detail::is_vector<T>::value) {
      line(std::string(detail::ros_type<typename T::value_type>()) + "[]", name, unit, doc);
    } else {
      line(detail::ros_type<T>(), name, unit, doc);
    }
  }
  template <class Sub>
  void group(const char* name, Sub& sub) { enter(*this, name, sub); }
  [[nodiscard]] const std::string& text() const { return text_; }

 private:
  void line(const std::string& type, const char* name, const char* unit, const char* doc) {
    text_ += type + " " + prefix + name + "  # [" + unit + "] " + doc + "\n";
  }
  std::string text_;
};

template <class R>
std::string schema_text() {
  R r{};
  SchemaWriter w;
  r.visit(w);
  return w.text();
}

// --- CDR encode -------------------------------------------------------------------------

class CdrEncoder {
 public:
  // Appends to `out` (cleared first). `out` keeps its capacity between records.
  explicit CdrEncoder(std::vector<std::uint8_t>& out) : out_(out) {
    out_.assign(4, 0);
    out_[1] = 0x01;  // {0, 1, 0, 0}: CDR_LE, no options
  }
  template <class T>
  void operator()(const char* /*name*/, const T& value, const char* /*unit*/, const char* /*doc*/) {
    put(value);
  }
  template <class Sub>
  void group(const char* /*name*/, Sub& sub) { sub.visit(*this); }

 private:
  void align(std::size_t n) {
    while ((out_.size() - 4) % n != 0) out_.push_back(0);
  }
  template <class T>
  void put(const T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      put(static_cast<std::uint32_t>(v.size() + 1));
      out_.insert(out_.end(), v.begin(), v.end());
      out_.push_back(0);
    } else if constexpr (detail::is_std_array<T>::value) {
      for (const auto& e : v) put(e);
    } else if constexpr (detail::is_vector<T>::value) {
      put(static_cast<std::uint32_t>(v.size()));
      for (const auto& e : v) put(e);
    } else {
      static_assert(std::is_arithmetic_v<T>);
      align(sizeof(T));
      const std::size_t at = out_.size();
      out_.resize(at + sizeof(T));
      std::memcpy(out_.data() + at, &v, sizeof(T));  // little-endian hosts only (x86_64, aarch64)
    }
  }
  std::vector<std::uint8_t>& out_;
};

template <class R>
void encode(const R& record, std::vector<std::uint8_t>& out) {
  CdrEncoder e(out);
  const_cast<R&>(record).visit(e);  // visit is one definition for reading and writing; the encoder only reads
}

// --- CDR decode -------------------------------------------------------------------------

class CdrDecoder {
 public:
  CdrDecoder(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {
    if (n_ < 4) throw DecodeError("message shorter than its CDR header");
    if (p_[0] != 0x00 || p_[1] != 0x01) throw DecodeError("not little-endian CDR (encapsulation " + std::to_string(p_[1]) + ")");
    pos_ = 4;
  }
  template <class T>
  void operator()(const char* name, T& value, const char* /*unit*/, const char* /*doc*/) {
    field_ = name;
    get(value);
  }
  template <class Sub>
  void group(const char* /*name*/, Sub& sub) { sub.visit(*this); }
  [[nodiscard]] std::size_t remaining() const { return n_ - pos_; }

 private:
  void need(std::size_t k) {
    if (pos_ + k > n_) {
      throw DecodeError(std::string("message ends inside field '") + field_ + "' (" + std::to_string(n_) + " bytes)");
    }
  }
  void align(std::size_t n) {
    while ((pos_ - 4) % n != 0) {
      need(1);
      ++pos_;
    }
  }
  template <class T>
  void get(T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      std::uint32_t len = 0;
      get(len);
      if (len == 0) throw DecodeError(std::string("field '") + field_ + "': string without its NUL");
      need(len);
      v.assign(reinterpret_cast<const char*>(p_ + pos_), len - 1);
      pos_ += len;
    } else if constexpr (detail::is_std_array<T>::value) {
      for (auto& e : v) get(e);
    } else if constexpr (detail::is_vector<T>::value) {
      std::uint32_t len = 0;
      get(len);
      // Each element takes at least one byte: a length beyond the message is malformed,
      // and must not become a huge allocation.
      if (len > n_ - pos_) throw DecodeError(std::string("field '") + field_ + "': sequence longer than the message");
      v.resize(len);
      for (auto& e : v) get(e);
    } else {
      align(sizeof(T));
      need(sizeof(T));
      if constexpr (std::is_same_v<T, bool>) {
        if (p_[pos_] > 1) throw DecodeError(std::string("field '") + field_ + "': bool byte " + std::to_string(p_[pos_]));
      }
      std::memcpy(&v, p_ + pos_, sizeof(T));
      pos_ += sizeof(T);
    }
  }
  const std::uint8_t* p_;
  std::size_t n_, pos_ = 0;
  const char* field_ = "";
};

template <class R>
void decode(const std::uint8_t* data, std::size_t size, R& out) {
  CdrDecoder d(data, size);
  out.visit(d);
}

// --- flat columns (CSV, JSON) ---------------------------------------------------------------

// Names of the scalar columns, arrays as name_0..name_{N-1}; strings are a column, sequences
// are not (a CSV row has no room for them: export writes them elsewhere).
class ColumnNames : public detail::Prefixed {
 public:
  template <class T>
  void operator()(const char* name, T& /*value*/, const char* unit, const char* /*doc*/) {
    if constexpr (detail::is_std_array<T>::value) {
      for (std::size_t i = 0; i < std::tuple_size_v<T>; ++i) add(prefix + name + "_" + std::to_string(i), unit);
    } else if constexpr (!detail::is_vector<T>::value) {
      add(prefix + name, unit);
    }
  }
  template <class Sub>
  void group(const char* name, Sub& sub) { enter(*this, name, sub); }
  std::vector<std::string> names, units;

 private:
  void add(std::string n, const char* unit) {
    names.push_back(std::move(n));
    units.emplace_back(unit);
  }
};

template <class R>
ColumnNames columns() {
  R r{};
  ColumnNames c;
  r.visit(c);
  return c;
}

// The values of those columns as text, in the same order: integers exactly, doubles with
// 17 significant digits (they read back bit for bit).
class ColumnValues {
 public:
  template <class T>
  void operator()(const char* /*name*/, const T& value, const char* /*unit*/, const char* /*doc*/) {
    if constexpr (detail::is_std_array<T>::value) {
      for (const auto& e : value) put(e);
    } else if constexpr (!detail::is_vector<T>::value) {
      put(value);
    }
  }
  template <class Sub>
  void group(const char* /*name*/, Sub& sub) { sub.visit(*this); }
  std::vector<std::string> values;

 private:
  template <class T>
  void put(const T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      values.push_back(v);
    } else if constexpr (std::is_same_v<T, double>) {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      values.emplace_back(buf);
    } else if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, std::uint8_t>) {
      values.push_back(std::to_string(static_cast<unsigned>(v)));
    } else {
      values.push_back(std::to_string(v));
    }
  }
};

template <class R>
std::vector<std::string> column_values(const R& record) {
  ColumnValues c;
  const_cast<R&>(record).visit(c);
  return std::move(c.values);
}

}  // namespace convoy::fieldlog
