// Safety state: the link watchdog and the e-stop latch. The app checks it before
// anything else in every pass and stops the drive when it says so.
#pragma once

#include <stdint.h>

namespace safety {

class Safety {
 public:
  Safety() { reset(0, 0); }

  // Link lost (no frame yet), e-stop clear, no trip; now_ms, now_us is boot time.
  void reset(uint32_t now_ms, uint32_t now_us);

  // A valid frame arrived (read at now_ms, now_us): the link is alive.
  void feed(uint32_t now_ms, uint32_t now_us);

  // Returns true exactly once when the link goes from alive to lost: no valid frame for
  // timeout_ms, less config::kWatchdogEarlyUs so that the motors are stopped within
  // timeout_ms of the frame's arrival. Timed in us: millis() on the Uno may lag by 2 ms.
  // The caller stops the motors and reports LINK_LOST.
  bool link_expired(uint32_t now_us, uint16_t timeout_ms);

  bool link_ok() const { return link_ok_; }

  // The companion said goodbye (BYE): the link is closed, not lost. The watchdog has
  // nothing to guard until the next frame, so the silence after a normal end is no trip;
  // the "stopped by the watchdog" flag of an earlier trip is cleared.
  void end_session() {
    link_ok_ = false;
    watchdog_stopped_ = false;
  }

  // [ms] since the last valid frame (or since boot), saturating at 65535.
  uint16_t link_age_ms(uint32_t now_ms) const;

  void latch_estop() { estop_ = true; }
  void clear_estop() { estop_ = false; }
  bool estop() const { return estop_; }

  // Set when the watchdog stopped the robot; cleared by the next DRIVE.
  bool watchdog_stopped() const { return watchdog_stopped_; }
  void clear_watchdog_stopped() { watchdog_stopped_ = false; }

  uint16_t trips() const { return trips_; }

 private:
  uint32_t last_frame_ms_;
  uint32_t last_frame_us_;
  bool link_ok_;
  bool estop_;
  bool watchdog_stopped_;
  uint16_t trips_;
};

}  // namespace safety
