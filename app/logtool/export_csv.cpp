#include "export_csv.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "convoy/fieldlog/cdr.hpp"

namespace convoy::logtool {

namespace {

// The units of a record's sequence fields (the columns ColumnNames leaves out).
class SequenceUnits {
 public:
  template <class T>
  void operator()(const char* name, T& /*value*/, const char* unit, const char* /*doc*/) {
    if constexpr (fieldlog::detail::is_vector<T>::value) units[name] = unit;
  }
  template <class Sub>
  void group(const char* /*name*/, Sub& /*sub*/) {}
  std::map<std::string, std::string> units;
};

template <class R>
std::string sequence_unit(const char* field) {
  R r{};
  SequenceUnits u;
  r.visit(u);
  return u.units.at(field);
}

// A double as fieldlog::ColumnValues writes one: 17 significant digits.
std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string quoted(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + '"';
}

class CsvFile {
 public:
  explicit CsvFile(std::string path) : path_(std::move(path)), out_(path_, std::ios::binary | std::ios::trunc) {
    if (!out_) throw std::runtime_error(path_ + ": cannot create");
  }
  void header(const fieldlog::ColumnNames& c, const std::vector<std::pair<std::string, std::string>>& extra = {}) {
    std::vector<std::string> cells;
    for (std::size_t k = 0; k < c.names.size(); ++k) cells.push_back(c.names[k] + "[" + c.units[k] + "]");
    for (const auto& [name, unit] : extra) cells.push_back(name + "[" + unit + "]");
    line(cells, false);
  }
  void row(const std::vector<std::string>& cells) { line(cells, true); }
  ExportedFile close(std::uint64_t messages) {
    out_.flush();
    if (!out_) throw std::runtime_error(path_ + ": write failed");
    out_.close();
    return {path_, rows_, messages};
  }

 private:
  void line(const std::vector<std::string>& cells, bool data) {
    for (std::size_t k = 0; k < cells.size(); ++k) {
      if (k) out_ << ',';
      out_ << quoted(cells[k]);
    }
    out_ << '\n';
    if (data) ++rows_;
  }
  std::string path_;
  std::ofstream out_;
  std::uint64_t rows_ = 0;
};

std::string path_in(const std::string& dir, const char* topic) {
  return (std::filesystem::path(dir) / csv_name(topic)).string();
}

// A record without sequences: a row per message.
template <class R>
void flat(const std::vector<R>& v, const std::string& dir, std::vector<ExportedFile>& out) {
  if (v.empty()) return;
  CsvFile f(path_in(dir, R::kTopic));
  f.header(fieldlog::columns<R>());
  for (const R& r : v) f.row(fieldlog::column_values(r));
  out.push_back(f.close(v.size()));
}

void grids(const std::vector<fieldlog::Grid>& v, const std::string& dir, std::vector<ExportedFile>& out) {
  if (v.empty()) return;
  CsvFile f(path_in(dir, fieldlog::Grid::kTopic));
  const std::string cell_unit = sequence_unit<fieldlog::Grid>("cell");
  f.header(fieldlog::columns<fieldlog::Grid>(),
           {{"ix", cell_unit}, {"iy", cell_unit}, {"count", sequence_unit<fieldlog::Grid>("count")}});
  for (const auto& g : v) {
    const std::vector<std::string> scalars = fieldlog::column_values(g);
    const std::size_t n = std::min(g.cell.size(), g.count.size());
    if (n == 0) {  // an empty grid still has its pose and time: one row, the cell columns empty
      std::vector<std::string> cells = scalars;
      cells.resize(cells.size() + 3);
      f.row(cells);
    }
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<std::string> cells = scalars;
      const std::uint32_t c = g.cell[k];
      const auto nx = static_cast<std::uint32_t>(g.cells_x > 0 ? g.cells_x : 0);
      cells.push_back(std::to_string(nx ? c % nx : c));
      cells.push_back(std::to_string(nx ? c / nx : 0u));
      cells.push_back(std::to_string(static_cast<unsigned>(g.count[k])));
      f.row(cells);
    }
  }
  out.push_back(f.close(v.size()));
}

void missions(const std::vector<fieldlog::Mission>& v, const std::string& dir, std::vector<ExportedFile>& out) {
  if (v.empty()) return;
  CsvFile f(path_in(dir, fieldlog::Mission::kTopic));
  f.header(fieldlog::columns<fieldlog::Mission>(),
           {{"index", "-"}, {"x", sequence_unit<fieldlog::Mission>("x")}, {"y", sequence_unit<fieldlog::Mission>("y")}});
  for (const auto& m : v) {
    const std::vector<std::string> scalars = fieldlog::column_values(m);
    const std::size_t n = std::min(m.x.size(), m.y.size());
    if (n == 0) {  // a mission without waypoints (refused) is still there: one row, index, x, y empty
      std::vector<std::string> cells = scalars;
      cells.resize(cells.size() + 3);
      f.row(cells);
    }
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<std::string> cells = scalars;
      cells.push_back(std::to_string(k));
      cells.push_back(number(m.x[k]));
      cells.push_back(number(m.y[k]));
      f.row(cells);
    }
  }
  out.push_back(f.close(v.size()));
}

}  // namespace

std::string csv_name(const std::string& topic) {
  const auto slash = topic.find_last_of('/');
  return (slash == std::string::npos ? topic : topic.substr(slash + 1)) + ".csv";
}

std::vector<ExportedFile> export_csv(const fieldlog::LogFile& f, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("--csv " + dir + ": cannot create the directory (" + ec.message() + ")");
  std::vector<ExportedFile> out;
  flat(f.periods, dir, out);
  flat(f.modes, dir, out);
  flat(f.rx, dir, out);
  flat(f.station, dir, out);
  missions(f.missions, dir, out);
  grids(f.grids, dir, out);
  flat(f.profiles, dir, out);
  flat(f.counters, dir, out);
  flat(f.can, dir, out);
  return out;
}

}  // namespace convoy::logtool
