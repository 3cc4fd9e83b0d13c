// The perception task (real-time, below control): drains the LiDAR's UDP socket (the
// VLP-16 driver, hal/lidar) and, for every completed revolution, masks truck i-1 and
// i+1 out of it at their predicted poses, builds the obstacle grid, checks that the
// neighbours are where they say they are, and hands on the results: the masked cloud to
// cloud_out (triple buffer), the grid to control (triple buffer), the trust verdicts to
// control (seqlock). One scan's work is a few hundred microseconds once per 100 ms; it
// runs below the DDS receive thread (neighbour states are short and latency-critical)
// and far below control.
#include <cmath>

#include "convoy/stack/neighbour_track.hpp"
#include "convoyd/process.hpp"

namespace convoy::convoyd {

namespace {
constexpr double kMaxScanPoseGapS = 0.3;  // [s] scan stamp against the newest pose
constexpr double kMaxImuAgeS = 0.1;       // [s] IMU sample against the pose
}  // namespace


void perception_task(Process& p) {
  Setup& su = p.setup;
  const int self = su.cfg.runtime.truck_index;
  const bool lead_expected = self > 1;
  const bool follow_expected = self < su.cfg.runtime.convoy_size;
  PerceptionCounters& c = p.perception;
  bool epoch_set = false;
  periodic(p, TaskId::kPerception, task(TaskId::kPerception).spec.period_ns, [&](std::int64_t) {
    if (!su.lidar) return;
    if (!epoch_set) {  // mission time 0 is fixed only at the run switch
      su.lidar->set_epoch(p.t0_ns);
      epoch_set = true;
    }
    if (!su.lidar->poll()) return;
    const hal::LidarScan& scan = su.lidar->latest();
    EgoSample ego;
    if (!p.ch.ego.load(ego)) return;  // no pose yet: nothing to put the scan against
    const hal::Odometry& o = ego.odom;
    // A scan far from the newest pose (a LiDAR clock gone wrong, or the pose stale) cannot
    // be placed: counted, not processed, and nothing is published for it.
    if (!(std::abs(scan.t - o.t) <= kMaxScanPoseGapS)) {
      c.invalid_input.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    c.scans.fetch_add(1, std::memory_order_relaxed);
    // The gyro's yaw rate while the IMU streams; a stale sample (a dead IMU) is not held:
    // the arc falls back to straight, and it is counted.
    double yaw_rate = ego.imu.gyro[2];
    if (!(std::abs(ego.imu.t - o.t) <= kMaxImuAgeS) || !std::isfinite(yaw_rate)) {
      yaw_rate = 0.0;
      c.imu_stale.fetch_add(1, std::memory_order_relaxed);
    }
    const perception::EgoMotion em = perception::ego_at_scan(o.t, o.px, o.py, o.yaw, o.v, yaw_rate, scan.t);
    perception::NeighbourTracks tracks{};
    stack::HeardState h;
    const double max_age = su.truck->params().neighbour_timeout_s;
    if (lead_expected && p.ch.lead.load(h)) {
      tracks[perception::index(perception::Side::kLead)] = stack::neighbour_track(h, scan.t, max_age);
    }
    if (follow_expected && p.ch.follow.load(h)) {
      tracks[perception::index(perception::Side::kFollow)] = stack::neighbour_track(h, scan.t, max_age);
    }

    MaskedCloud& out = p.ch.cloud.write_slot();
    perception::ObstacleGrid& grid = p.ch.grid.write_slot();
    const perception::PipelineResult r = su.perception->process(scan, em, tracks, out.cloud, grid);
    out.stamp_ns = scan.stamp_ns;
    out.seq = scan.seq;
    // An unusable scan (non-finite pose or times) leaves an empty cloud: not sent on.
    if (r.mask.status == perception::MaskStatus::kOk) p.ch.cloud.publish();
    // Only a usable grid goes on: control keeps the last good one until it is too old
    // (a single bad scan must not drop the planner out of an avoidance manoeuvre).
    if (grid.valid()) {
      // To the field log first (a copy into its ring), so that every grid control can
      // take is in the log; then to control.
      if (su.field_log) (void)p.ch.grid_log.try_push(grid);
      p.ch.grid.publish();
    }

    NeighbourTrust trust;
    trust.scan_seq = scan.seq;
    trust.t = scan.t;
    for (int s = 0; s < perception::kSides; ++s) {
      const auto side = static_cast<perception::Side>(s);
      const perception::NeighbourVerdict& v = r.verdict[s];
      trust.untrusted[s] = su.perception->untrusted(side);
      auto& per = c.side[static_cast<std::size_t>(s)];
      switch (v.state) {
        case perception::Agreement::kAgrees: per.agrees.fetch_add(1, std::memory_order_relaxed); break;
        case perception::Agreement::kDisagrees: per.disagrees.fetch_add(1, std::memory_order_relaxed); break;
        case perception::Agreement::kUnknown: per.unknown.fetch_add(1, std::memory_order_relaxed); break;
      }
      per.removed.fetch_add(r.mask.removed(side), std::memory_order_relaxed);
      per.untrusted_now.store(trust.untrusted[s], std::memory_order_relaxed);
    }
    p.ch.trust.store(trust);
    c.points_in.fetch_add(scan.cloud.size(), std::memory_order_relaxed);
    c.points_kept.fetch_add(r.mask.kept, std::memory_order_relaxed);
    c.non_finite.fetch_add(r.mask.non_finite, std::memory_order_relaxed);
    c.overflow.fetch_add(r.mask.overflow, std::memory_order_relaxed);
    if (r.mask.status != perception::MaskStatus::kOk) c.invalid_input.fetch_add(1, std::memory_order_relaxed);
    c.occupied_cells.store(r.grid.occupied_cells, std::memory_order_relaxed);
  });
}

// Not real-time: Cyclone allocates while it serializes a cloud. Takes the newest masked
// cloud, if one came since the last, and writes it as sensor_msgs/PointCloud2.
void cloud_out_task(Process& p) {
  Setup& su = p.setup;
  periodic(p, TaskId::kCloudOut, task(TaskId::kCloudOut).spec.period_ns, [&](std::int64_t) {
    if (!su.cloud_writer) return;
    const MaskedCloud* m = nullptr;
    if (!p.ch.cloud.read(m)) return;
    // ROS time is the realtime clock: the offset fixed at the start, as for message times.
    (void)su.cloud_writer->write(m->cloud, m->stamp_ns + (p.t0_real_ns - p.t0_ns));
  });
}

}  // namespace convoy::convoyd
