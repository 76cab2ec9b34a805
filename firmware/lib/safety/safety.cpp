#include "safety.h"

namespace safety {

void Safety::reset(uint32_t now_ms) {
  last_frame_ms_ = now_ms;
  link_ok_ = false;
  estop_ = false;
  watchdog_stopped_ = false;
  trips_ = 0;
}

void Safety::feed(uint32_t now_ms) {
  last_frame_ms_ = now_ms;
  link_ok_ = true;
}

bool Safety::link_expired(uint32_t now_ms, uint16_t timeout_ms) {
  if (!link_ok_ || now_ms - last_frame_ms_ < timeout_ms) return false;
  link_ok_ = false;
  watchdog_stopped_ = true;
  ++trips_;
  return true;
}

uint16_t Safety::link_age_ms(uint32_t now_ms) const {
  const uint32_t age = now_ms - last_frame_ms_;
  return age > 0xFFFF ? 0xFFFF : static_cast<uint16_t>(age);
}

}  // namespace safety
