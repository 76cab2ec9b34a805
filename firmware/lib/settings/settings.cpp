#include "settings.h"

#include "config.h"
#include "errors.h"
#include "messages.h"

namespace settings {

namespace {

struct Range {
  int16_t min;
  int16_t max;
  int16_t fallback;  // the default
};

// Indexed by key - 1. A switch keeps the table in flash on the AVR without PROGMEM reads.
Range range_of(uint8_t key) {
  using namespace config;
  switch (key) {
    case kRampRate: return {kRampRateMin, kRampRateMax, kRampRateDefault};
    case kWatchdogMs: return {kWatchdogMsMin, kWatchdogMsMax, kWatchdogMsDefault};
    case kTrimLeftPct:
    case kTrimRightPct: return {kTrimPctMin, kTrimPctMax, kTrimPctDefault};
    case kMapM1:
    case kMapM2: return {kPortLeft, kPortUnused, kPortRight};  // seed 002: right = M1+M2
    case kMapM3:
    case kMapM4: return {kPortLeft, kPortUnused, kPortLeft};   // seed 002: left = M3+M4
    case kServoMinDeg: return {0, kServoDegLimit, kServoMinDegDefault};
    case kServoMaxDeg: return {0, kServoDegLimit, kServoMaxDegDefault};
    case kPanCentreDeg: return {0, kServoDegLimit, kPanCentreDegDefault};
    case kPanLeftDeg: return {0, kServoDegLimit, kPanLeftDegDefault};
    case kPanRightDeg: return {0, kServoDegLimit, kPanRightDegDefault};
    case kPanSettleMs: return {0, kPanSettleMsMax, kPanSettleMsDefault};
    case kMaxOutput: return {kMaxOutputMin, kOutputLimit, kMaxOutputDefault};
    default: return {0, -1, 0};  // empty range: not a key
  }
}

bool is_key(uint8_t key) { return key >= kRampRate && key < kKeyEnd; }

}  // namespace

void Settings::reset() {
  for (uint8_t key = kRampRate; key < kKeyEnd; ++key) values_[key - 1] = range_of(key).fallback;
}

uint8_t Settings::set(uint8_t key, int16_t value) {
  if (!is_key(key)) return protocol::kErrBadKey;
  const Range r = range_of(key);
  if (value < r.min || value > r.max) return protocol::kErrOutOfRange;
  const int16_t previous = values_[key - 1];
  values_[key - 1] = value;
  if (!servo_order_holds()) {
    values_[key - 1] = previous;
    return protocol::kErrOutOfRange;
  }
  return protocol::kErrNone;
}

uint8_t Settings::get(uint8_t key, int16_t* value) const {
  if (!is_key(key)) return protocol::kErrBadKey;
  *value = values_[key - 1];
  return protocol::kErrNone;
}

uint8_t Settings::preset_deg(uint8_t look) const {
  switch (look) {
    case protocol::kLookLeft: return static_cast<uint8_t>(v(kPanLeftDeg));
    case protocol::kLookRight: return static_cast<uint8_t>(v(kPanRightDeg));
    default: return static_cast<uint8_t>(v(kPanCentreDeg));
  }
}

bool Settings::servo_order_holds() const {
  const int16_t lo = v(kServoMinDeg);
  const int16_t hi = v(kServoMaxDeg);
  for (uint8_t key = kPanCentreDeg; key <= kPanRightDeg; ++key) {
    if (v(key) < lo || v(key) > hi) return false;
  }
  return lo <= hi;
}

}  // namespace settings
