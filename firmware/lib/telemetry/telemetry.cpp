#include "telemetry.h"

#include "messages.h"

namespace telemetry {

uint8_t encode_status(const Snapshot& s, uint8_t* out) {
  using namespace protocol;
  put_u32(out + 0, s.uptime_ms);
  put_i16(out + 4, s.target_left);
  put_i16(out + 6, s.target_right);
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) put_i16(out + 8 + 2 * p, s.output[p]);
  out[16] = s.servo_deg;
  out[17] = s.flags;
  put_u16(out + 18, s.link_age_ms);
  put_u16(out + 20, s.frames_ok);
  put_u16(out + 22, s.crc_errors);
  put_u16(out + 24, s.framing_errors);
  put_u16(out + 26, s.command_errors);
  put_u16(out + 28, s.watchdog_trips);
  put_u32(out + 30, s.rx_bytes);
  if (!s.has_encoders) return kStatusBlockLen;
  put_i32(out + 34, s.ticks_left);
  put_i32(out + 38, s.ticks_right);
  return kStatusBlockEncodersLen;
}

void Schedule::set_period(uint16_t period_ms, uint32_t now_ms) {
  period_ms_ = period_ms;
  next_ms_ = now_ms + period_ms;
}

bool Schedule::due(uint32_t now_ms) {
  if (period_ms_ == 0 || static_cast<int32_t>(now_ms - next_ms_) < 0) return false;
  next_ms_ += period_ms_;
  // After a long stall, restart the cadence from now instead of bursting to catch up.
  if (static_cast<int32_t>(now_ms - next_ms_) >= 0) next_ms_ = now_ms + period_ms_;
  return true;
}

void Odometer::reset(uint16_t raw_left, uint16_t raw_right) {
  raw_[0] = raw_left;
  raw_[1] = raw_right;
  last_dir_[0] = last_dir_[1] = 1;
  ticks_[0] = ticks_[1] = 0;
}

void Odometer::update(uint16_t raw_left, uint16_t raw_right, int8_t dir_left,
                      int8_t dir_right) {
  const uint16_t raw[2] = {raw_left, raw_right};
  const int8_t dir[2] = {dir_left, dir_right};
  for (uint8_t i = 0; i < 2; ++i) {
    if (dir[i] != 0) last_dir_[i] = dir[i];
    const uint16_t edges = static_cast<uint16_t>(raw[i] - raw_[i]);  // wraps correctly
    raw_[i] = raw[i];
    ticks_[i] += last_dir_[i] > 0 ? static_cast<int32_t>(edges) : -static_cast<int32_t>(edges);
  }
}

}  // namespace telemetry
