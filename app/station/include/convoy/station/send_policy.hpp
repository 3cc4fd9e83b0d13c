#pragma once
// When convoy-station sends its command: re-sent every resend_s (twice a second); a stop
// (the dead-man let go, the joystick lost) at once, but never two sends within
// min_gap_s, so the station stays at 1/min_gap_s commands a second at most, inside truck
// 1's rate limit (comms::CommandLimits: 10 a second), which would refuse a stop above it
// and keep the previous command; and with the joystick lost, one stop and then nothing,
// so truck 1's station-silence timeout holds it stopped. Pure, allocation-free.
namespace convoy::station {

class SendPolicy {
 public:
  static constexpr double kResendS = 0.5;
  static constexpr double kMinGapS = 0.2;

  // A stop to send before the next re-send.
  void stop_now() { urgent_ = true; }
  // The joystick is lost: its stop goes out once, at once, then nothing.
  void lost() {
    lost_ = true;
    lost_stop_sent_ = false;
    urgent_ = true;
  }
  // The joystick is taken again: re-sends as before.
  void back() { lost_ = false; }
  [[nodiscard]] bool silent() const { return lost_ && lost_stop_sent_; }

  // At t [s, increasing]: whether to send the command now.
  [[nodiscard]] bool due(double t) {
    if (!(t >= next_ || (urgent_ && t >= last_ + kMinGapS))) return false;
    next_ = t + kResendS;
    last_ = t;
    urgent_ = false;
    if (lost_) {
      if (lost_stop_sent_) return false;
      lost_stop_sent_ = true;
    }
    return true;
  }

 private:
  double next_ = 0.0, last_ = -1e9;
  bool urgent_ = false, lost_ = false, lost_stop_sent_ = false;
};

}  // namespace convoy::station
