#include "safety.h"

#include "config.h"

namespace safety {

void Safety::reset(uint32_t now_ms, uint32_t now_us) {
  last_frame_ms_ = now_ms;
  last_frame_us_ = now_us;
  link_ok_ = false;
  estop_ = false;
  watchdog_stopped_ = false;
  trips_ = 0;
}

void Safety::feed(uint32_t now_ms, uint32_t now_us) {
  last_frame_ms_ = now_ms;
  last_frame_us_ = now_us;
  link_ok_ = true;
}

bool Safety::link_expired(uint32_t now_us, uint16_t timeout_ms) {
  // Signed: a frame read later in the pass than now_us is younger than zero. The link is
  // checked every pass, so no age comes near the 71-minute wrap of micros().
  const int32_t age_us = static_cast<int32_t>(now_us - last_frame_us_);
  const int32_t limit_us = static_cast<int32_t>(timeout_ms) * 1000 - config::kWatchdogEarlyUs;
  if (!link_ok_ || age_us < limit_us) return false;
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
