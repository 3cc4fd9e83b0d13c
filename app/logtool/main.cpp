// convoy-log: reads convoyd's field logs (MCAP, app/fieldlog). README.md beside this file.
//
//   convoy-log info FILE [--json]
//   convoy-log metrics FILE... [--json]          (one file per truck of one run)
//   convoy-log export FILE --csv DIR
//   convoy-log plot FILE... --out DIR
//   convoy-log replay FILE... [--json] [--controller FILE] [--truck-config FILE]
//
// Exit status: 0 done (for replay: no mismatch), 1 replay found a mismatch, 2 a file
// that cannot be read, logs metrics refuses to put together, or a bad command line.
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "convoy/config/yaml_reader.hpp"
#include "convoy/fieldlog/log_file.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "export_csv.hpp"
#include "info.hpp"
#include "metrics.hpp"
#include "plot_log.hpp"
#include "replay.hpp"

namespace {

using namespace convoy;

std::vector<fieldlog::LogFile> read_all(const std::vector<std::string>& files) {
  std::vector<fieldlog::LogFile> logs;
  for (const auto& f : files) {
    logs.push_back(fieldlog::read_log(f));
    const fieldlog::LogFile& l = logs.back();
    if (l.read.truncated) std::fprintf(stderr, "convoy-log: %s: %s; read up to there\n", f.c_str(), l.read.problem.c_str());
    if (l.read.chunks > 0) {
      std::fprintf(stderr, "convoy-log: %s: %llu chunks not read (convoyd writes none: a file rewritten by another "
                   "tool; `mcap recover` or an unchunked copy reads here)\n",
                   f.c_str(), static_cast<unsigned long long>(l.read.chunks));
    }
    for (const auto& t : l.foreign_schemas) {
      std::fprintf(stderr, "convoy-log: %s: channel %s was written by a build whose record differs: not read\n",
                   f.c_str(), t.c_str());
    }
    if (l.decode_errors) {
      std::fprintf(stderr, "convoy-log: %s: %llu messages not decoded, the first: %s\n", f.c_str(),
                   static_cast<unsigned long long>(l.decode_errors), l.first_decode_error.c_str());
    }
  }
  return logs;
}

int replay(const std::vector<std::string>& files, bool json, const std::string& controller, const std::string& truck) {
  logtool::ReplayOptions o;
  if (!truck.empty()) {
    o.truck_text = config::yaml::read_file(truck, "truck config");
    o.truck_source = truck;
  }
  if (!controller.empty()) {
    o.controller_text = config::yaml::read_file(controller, "controller config");
    o.controller_source = controller;
  }
  const logtool::ReplayResult r = logtool::replay(read_all(files), o);
  if (json) {
    std::printf("%s\n", logtool::to_json(r).dump(2).c_str());
  } else {
    std::printf("replayed %llu periods (recorded by %s; truck file %s, controller %s): %llu command mismatches, "
                "%llu mode mismatches\n",
                static_cast<unsigned long long>(r.records), r.recorded_version.c_str(), r.truck_source.c_str(),
                r.controller_source.c_str(),
                static_cast<unsigned long long>(r.mismatches), static_cast<unsigned long long>(r.mode_mismatches));
    if (r.first_mismatch) {
      const auto& m = *r.first_mismatch;
      std::printf("first at period %llu (t = %.3f s): recorded %.17g m/s, %.17g rad (%s); replayed %.17g m/s, %.17g "
                  "rad (%s)\n",
                  static_cast<unsigned long long>(m.period), m.t, m.recorded_speed, m.recorded_steer,
                  stack::to_string(static_cast<stack::RunMode>(m.recorded_mode)), m.replayed_speed, m.replayed_steer,
                  stack::to_string(static_cast<stack::RunMode>(m.replayed_mode)));
    }
    if (r.recorded_arch != r.replaying_arch) {
      std::printf("recorded on %s, replayed on %s: the maths library may round differently there, so a mismatch "
                  "from the first solve on may be that, not a change of behaviour\n",
                  r.recorded_arch.c_str(), r.replaying_arch.c_str());
    }
    if (r.gaps) {
      std::printf("%llu periods missing from the log (dropped), the first after period %llu: exact only before it\n",
                  static_cast<unsigned long long>(r.gaps), static_cast<unsigned long long>(*r.first_gap));
    }
    if (r.missing_grids || r.missing_missions) {
      std::printf("%llu grids and %llu missions the truck was given are not in the log\n",
                  static_cast<unsigned long long>(r.missing_grids), static_cast<unsigned long long>(r.missing_missions));
    }
  }
  return r.mismatches == 0 && r.mode_mismatches == 0 ? 0 : 1;
}

int info(const std::string& file, bool json) {
  const auto logs = read_all({file});
  const logtool::Info i = logtool::info(logs.front());
  if (json) {
    std::printf("%s\n", logtool::to_json(i).dump(2).c_str());
  } else {
    std::printf("%s", logtool::to_text(i).c_str());
  }
  return 0;
}

int metrics(const std::vector<std::string>& files, bool json) {
  const logtool::Metrics m = logtool::metrics(logtool::join_segments(read_all(files)));
  if (json) {
    std::printf("%s\n", logtool::to_json(m).dump(2).c_str());
  } else {
    std::printf("%s", logtool::to_text(m).c_str());
  }
  return 0;
}

int export_csv(const std::string& file, const std::string& dir) {
  const auto logs = read_all({file});
  const auto files = logtool::export_csv(logs.front(), dir);
  for (const auto& f : files) {
    std::printf("%s: %llu rows from %llu messages\n", f.path.c_str(), static_cast<unsigned long long>(f.rows),
                static_cast<unsigned long long>(f.messages));
  }
  if (files.empty()) std::printf("%s holds no messages: nothing written\n", file.c_str());
  return 0;
}

int plot(const std::vector<std::string>& files, const std::string& dir) {
  for (const auto& f : logtool::plot_logs(logtool::join_segments(read_all(files)), dir)) std::printf("%s\n", f.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"convoy-log: reads convoyd's field logs (MCAP)"};
  app.require_subcommand(1);

  std::string info_file;
  bool info_json = false;
  auto* in = app.add_subcommand("info", "what a log holds: channels, modes, counters, deadlines, solver, rejections");
  in->add_option("file", info_file, "the log")->required()->check(CLI::ExistingFile);
  in->add_flag("--json", info_json, "print JSON (README.md: the fields)");

  std::vector<std::string> metrics_files;
  bool metrics_json = false;
  auto* mt = app.add_subcommand(
      "metrics", "the paper's metrics (em1, em2, min gap) across the trucks' logs of one run, from their estimates");
  mt->add_option("files", metrics_files, "one log per truck")->required()->check(CLI::ExistingFile);
  mt->add_flag("--json", metrics_json, "print JSON: em1_mean, em2_mean, min_gap_m, pairs, ...");

  std::string export_file, export_dir;
  auto* ex = app.add_subcommand("export", "write every channel as CSV, one file per channel");
  ex->add_option("file", export_file, "the log")->required()->check(CLI::ExistingFile);
  ex->add_option("--csv", export_dir, "the directory the CSV files go to (created)")->required();

  std::vector<std::string> plot_files;
  std::string plot_dir;
  auto* pl = app.add_subcommand("plot", "SVG pictures of a run: paths, gaps, speeds, modes, solve times");
  pl->add_option("files", plot_files, "the trucks' logs of one run (one is enough for all but the gaps)")
      ->required()
      ->check(CLI::ExistingFile);
  pl->add_option("--out", plot_dir, "the directory the pictures go to (created)")->required();

  std::vector<std::string> replay_files;
  bool replay_json = false;
  std::string replay_controller, replay_truck;
  auto* rp = app.add_subcommand(
      "replay", "feed the recorded inputs through the truck step and compare every command with the recorded one");
  rp->add_option("files", replay_files, "the log (and its rotated files, in order)")->required()->check(CLI::ExistingFile);
  rp->add_flag("--json", replay_json, "print JSON: records, mismatches, first_mismatch, ...");
  rp->add_option("--controller", replay_controller, "replay with this controller file instead of the logged one")
      ->check(CLI::ExistingFile);
  rp->add_option("--truck-config", replay_truck,
                 "replay with this truck file instead of the logged one (its controller_file is not read: the "
                 "logged controller, or --controller)")
      ->check(CLI::ExistingFile);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*in) return info(info_file, info_json);
    if (*mt) return metrics(metrics_files, metrics_json);
    if (*ex) return export_csv(export_file, export_dir);
    if (*pl) return plot(plot_files, plot_dir);
    if (*rp) return replay(replay_files, replay_json, replay_controller, replay_truck);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convoy-log: %s\n", e.what());
    return 2;
  }
  return 2;
}
