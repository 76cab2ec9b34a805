// Telemetry: the status block of docs/protocol.md §3 and the schedule that sends it.
#pragma once

#include <stdint.h>

#include "config.h"

namespace telemetry {

// Everything the status block reports, gathered by the app.
struct Snapshot {
  uint32_t uptime_ms;
  int16_t target_left;                   // [units] before trim
  int16_t target_right;                  // [units]
  int16_t output[config::kMotorPorts];   // [units] per port, as driven now
  uint8_t servo_deg;                     // [deg]
  uint8_t flags;                         // protocol::StatusFlag bits
  uint16_t link_age_ms;                  // [ms]
  uint16_t frames_ok;
  uint16_t crc_errors;
  uint16_t framing_errors;
  uint16_t command_errors;
  uint16_t watchdog_trips;
  uint32_t rx_bytes;
  bool has_encoders;
  int32_t ticks_left;
  int32_t ticks_right;
};

// Writes the status block into out (protocol::kStatusBlockEncodersLen bytes of room);
// returns its length.
uint8_t encode_status(const Snapshot& s, uint8_t* out);

// When the next TELEMETRY frame is due.
class Schedule {
 public:
  Schedule() { set_period(0, 0); }

  // period_ms 0 turns telemetry off; the caller has range-checked it.
  void set_period(uint16_t period_ms, uint32_t now_ms);

  bool on() const { return period_ms_ != 0; }

  // True when a frame is due; it then counts as sent (a frame skipped for lack of
  // transmit room is not made up later: telemetry is a sample, not a log).
  bool due(uint32_t now_ms);

 private:
  uint16_t period_ms_;
  uint32_t next_ms_;
};

// Signed wheel ticks from raw single-channel encoder counts: single-channel encoders do
// not see direction, so each new edge takes the sign of what the side is driven with.
class Odometer {
 public:
  Odometer() { reset(0, 0); }

  void reset(uint16_t raw_left, uint16_t raw_right);

  // Adds the edges since the last call; dir_* is +1, 0 or -1 (a coasting wheel's edges
  // count in the direction it was last driven).
  void update(uint16_t raw_left, uint16_t raw_right, int8_t dir_left, int8_t dir_right);

  int32_t left() const { return ticks_[0]; }
  int32_t right() const { return ticks_[1]; }

 private:
  uint16_t raw_[2];
  int8_t last_dir_[2];
  int32_t ticks_[2];
};

}  // namespace telemetry
