#pragma once
// The checker: the convoy as the trucks' sim-truth topic shows it. Collisions between
// footprints, the smallest gap between consecutive trucks, and the paper's metrics
// e_m1 and e_m2 while the whole convoy is up. A truck it cannot hear stays in the checks.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "convoy/comms/dds_link.hpp"

namespace convoy::launch {

// The one door to the simulated world (scenario files, truck footprints): only
// checker.cpp includes its headers, so moving that world to another library edits
// that file and nothing else of the launcher.
class SimWorld {
 public:
  // Throws std::exception, naming the file, when the scenario cannot be read.
  explicit SimWorld(const std::string& scenario_file);
  ~SimWorld();
  SimWorld(const SimWorld&) = delete;
  SimWorld& operator=(const SimWorld&) = delete;

  [[nodiscard]] const std::string& scenario_name() const;
  [[nodiscard]] double target_speed_at(double t) const;
  // Between two trucks' footprints; 0 when they touch.
  [[nodiscard]] static double footprint_gap(const comms::TruthState& a, const comms::TruthState& b,
                                            double wheelbase_m);

 private:
  struct Scenario;
  std::unique_ptr<Scenario> scenario_;
};

struct CheckerParams {
  int trucks = 0;
  double wheelbase_m = 0.0;
  double k_min_gap = 0.0, lambda1 = 0.0;  // the desired gap: k_min_gap + lambda1 v_t
  double metrics_until = 0.0;  // launch time of the first fault: e_m1, e_m2 stop there
  double command_timeout_s = 0.1;  // the VESC's own timeout (vesc.command_timeout_ms)
};

// A stretch in which the checker could not hear a truck (killed, paused, cut off) and
// moved it by its motor controller's model instead.
struct Silence {
  int truck = 0;
  double from_s = 0.0;            // launch time of the last sample before it
  std::optional<double> to_s;     // launch time of the first live sample after it; none: never heard again
  std::optional<double> model_error_m;  // the largest distance between the model and a sample of its time
  int samples_compared = 0;       // samples dated within the silence (a stopped world catching up)
  std::optional<double> min_gap_m;  // the smallest footprint gap to a neighbour meanwhile
};

struct CheckSummary {
  int collisions = 0;
  std::vector<std::string> collision_log;
  std::optional<double> min_gap_m, em1_mean, em2_mean;  // none: never measured
  std::vector<double> max_speed_mps;  // by truck index (1-based), from truth
  std::vector<Silence> silences;      // the first kMaxSilences, in the order they began
  int silences_dropped = 0;           // beyond those
  std::optional<double> silent_model_error_m;  // the largest model error of all silences
};

// Every truck is in every check at every look, at one instant (now): each from its newest
// sim truth, moved over the sample's age by the model its motor controller follows when
// commands stop coming (the VESC's own timeout: coasting on the last speed and steering
// for command_timeout_s after the sample, then braking at the vehicle's deceleration
// limit to a stand). For a truck heard every period that is 20 ms of coasting; for one
// that went silent (killed, stopped, cut off) it is the whole silence. When its truth is
// heard again, truth replaces the model, and each sample dated within the silence is
// compared with what the model said for its time.
class ConvoyChecker {
 public:
  static constexpr double kSilentAfterS = 0.15;  // a sample older than this: silent
  static constexpr std::size_t kMaxSilences = 64;

  ConvoyChecker(const SimWorld& world, const CheckerParams& params);

  // Takes what the sim-truth topic holds; once every truck has been heard, checks the
  // convoy at launch time t.
  void look(comms::DdsLink& truth_topic, double t);
  // The same with the samples given and `now` (CLOCK_REALTIME [ns]) at launch time t.
  void look_at(const comms::TruthState* samples, int n, std::int64_t now, double t);
  [[nodiscard]] CheckSummary summary() const;
  // Where truck i is now, as the last look estimated it (a silent truck: by the model).
  [[nodiscard]] const comms::TruthState& estimate(int truck) const { return truth_[static_cast<std::size_t>(truck)].estimate; }

  // The motor controller's model: `s` moved `age_s` seconds after it was sampled.
  [[nodiscard]] static comms::TruthState follow_motor_controller(comms::TruthState s, double age_s,
                                                                 double command_timeout_s, double decel_mps2,
                                                                 double wheelbase_m);

 private:
  struct TruthTrack {
    bool seen = false;
    comms::TruthState last{};      // the newest sample, by its sample time
    comms::TruthState estimate{};  // at the last look's instant
    bool silent = false;
    Silence current;               // the silence under way (or the last one)
    std::optional<std::size_t> slot;  // its place in silences_, if it got one
    comms::TruthState base{};      // the sample the silence's model starts from
  };

  void read_truth(comms::DdsLink& truth_topic, std::int64_t now, double t);
  void check_now(std::int64_t now, double t);
  void take_sample(const comms::TruthState& s, std::int64_t now, double t);
  [[nodiscard]] bool all_seen() const;
  void estimate_now(std::int64_t now, double t, bool may_open_silences);
  void check_footprints(double t);
  void accumulate_metrics(double t);
  [[nodiscard]] double centre_distance(int a, int b) const;
  [[nodiscard]] static double launch_time(std::int64_t sample_ns, std::int64_t now, double t) {
    return t - static_cast<double>(now - sample_ns) * 1e-9;
  }

  const SimWorld& world_;
  CheckerParams params_;
  double decel_mps2_;
  std::vector<TruthTrack> truth_;  // by truck index (1-based)
  std::vector<double> max_speed_;
  std::array<comms::TruthState, 64> buf_{};
  std::set<std::pair<int, int>> touching_;
  int collisions_ = 0;
  std::vector<std::string> collision_log_;
  std::vector<Silence> silences_;
  int silences_dropped_ = 0;
  std::optional<double> max_model_error_;
  std::int64_t last_look_ns_ = 0;
  double min_gap_ = 1e300, em1_sum_ = 0, em2_sum_ = 0;
  long em1_n_ = 0, em2_n_ = 0;
};

}  // namespace convoy::launch
