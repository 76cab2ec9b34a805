#include "pan.h"

namespace pan {

void Pan::reset(uint8_t angle_deg, uint32_t now_ms) {
  angle_deg_ = angle_deg;
  settled_ = true;
  report_pending_ = false;
  moved_at_ms_ = now_ms;
  settle_ms_ = 0;
}

void Pan::command(uint8_t angle_deg, uint32_t now_ms, uint16_t settle_ms) {
  report_pending_ = true;
  if (angle_deg == angle_deg_ && settled_) return;
  angle_deg_ = angle_deg;
  settled_ = false;
  moved_at_ms_ = now_ms;
  settle_ms_ = settle_ms;
}

bool Pan::update(uint32_t now_ms) {
  if (!settled_ && now_ms - moved_at_ms_ >= settle_ms_) settled_ = true;
  if (settled_ && report_pending_) {
    report_pending_ = false;
    return true;
  }
  return false;
}

}  // namespace pan
