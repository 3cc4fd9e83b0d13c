#pragma once
// convoy-log export --csv: one CSV file per channel that has messages, named after its
// topic (/convoy/period -> period.csv). A header line of `name[unit]` columns from the
// record's one definition (fieldlog::columns), then a row per message: integers exactly,
// doubles with 17 significant digits (they read back bit for bit), strings quoted when
// they hold a comma or a quote. The two records with sequences get a row per element:
// grid.csv a row per non-empty cell (the grid's scalar columns, then ix, iy, count) and
// mission.csv a row per waypoint (the mission's scalar columns, then index, x, y); a grid
// without a non-empty cell or a mission without waypoints gets one row with those empty.
#include <cstdint>
#include <string>
#include <vector>

#include "convoy/fieldlog/log_file.hpp"

namespace convoy::logtool {

struct ExportedFile {
  std::string path;
  std::uint64_t rows = 0;      // data rows, the header not counted
  std::uint64_t messages = 0;  // the messages they came from
};

// Creates `dir` if need be. Throws std::runtime_error naming a file it cannot write.
[[nodiscard]] std::vector<ExportedFile> export_csv(const fieldlog::LogFile& f, const std::string& dir);

// The file a topic's CSV goes to: its last path element + ".csv".
[[nodiscard]] std::string csv_name(const std::string& topic);

}  // namespace convoy::logtool
