#pragma once
// convoy-log plot: pictures of one run from its trucks' logs, drawn with the plotting
// module convoy-sim uses (app/plot): map.svg (the paths over the logged scenario's walls,
// columns and ground), gaps.svg (with two or more trucks: each gap and d_desired),
// speeds.svg, modes.svg and solve.svg (the truck step's time and the iterations).
#include <string>
#include <vector>

#include "convoy/fieldlog/log_file.hpp"

namespace convoy::logtool {

// Writes the pictures into `dir` (created); returns the files written. Throws
// std::runtime_error (or MetricsRefused for logs of different runs) naming what is wrong.
std::vector<std::string> plot_logs(const std::vector<fieldlog::LogFile>& logs, const std::string& dir);

}  // namespace convoy::logtool
