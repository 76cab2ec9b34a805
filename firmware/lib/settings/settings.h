// Run-time configuration: the CONFIG_SET/CONFIG_GET keys of docs/protocol.md §7, their
// ranges and defaults (config.h). Values are kept in wire units (i16).
#pragma once

#include <stdint.h>

namespace settings {

enum Key : uint8_t {
  kRampRate = 1,       // [units/s] output slew rate of every port
  kWatchdogMs = 2,     // [ms] link watchdog timeout
  kTrimLeftPct = 3,    // [%] scale of the left target
  kTrimRightPct = 4,   // [%] scale of the right target
  kMapM1 = 5,          // PortMap of M1; M2..M4 follow
  kMapM2 = 6,
  kMapM3 = 7,
  kMapM4 = 8,
  kServoMinDeg = 9,    // [deg]
  kServoMaxDeg = 10,   // [deg]
  kPanCentreDeg = 11,  // [deg]
  kPanLeftDeg = 12,    // [deg]
  kPanRightDeg = 13,   // [deg]
  kPanSettleMs = 14,   // [ms]
  kMaxOutput = 15,     // [units] cap on every port output
  kKeyEnd = 16,        // one past the last key
};

// Which side a motor port drives, and whether its wiring is reversed.
enum PortMap : uint8_t {
  kPortLeft = 0,
  kPortRight = 1,
  kPortLeftInverted = 2,
  kPortRightInverted = 3,
  kPortUnused = 4,
};

enum Side : uint8_t { kLeft = 0, kRight = 1 };

// The side a mapped port drives (meaningless for kPortUnused).
inline Side port_side(PortMap map) {
  return (map == kPortRight || map == kPortRightInverted) ? kRight : kLeft;
}

// True when the port's motor turns the wheel backwards for a positive output.
inline bool port_inverted(PortMap map) {
  return map == kPortLeftInverted || map == kPortRightInverted;
}

class Settings {
 public:
  Settings() { reset(); }

  // Restores every key to its default.
  void reset();

  // Sets a key; returns protocol::kErrNone, kErrBadKey, or kErrOutOfRange (nothing
  // changes then). Servo limits and pan presets must keep min <= preset <= max.
  uint8_t set(uint8_t key, int16_t value);

  // Reads a key into *value; returns kErrNone or kErrBadKey.
  uint8_t get(uint8_t key, int16_t* value) const;

  int16_t ramp_rate() const { return v(kRampRate); }
  uint16_t watchdog_ms() const { return static_cast<uint16_t>(v(kWatchdogMs)); }
  int16_t trim_pct(Side side) const { return v(side == kLeft ? kTrimLeftPct : kTrimRightPct); }
  PortMap port_map(uint8_t port) const { return static_cast<PortMap>(v(kMapM1 + port)); }
  uint8_t servo_min_deg() const { return static_cast<uint8_t>(v(kServoMinDeg)); }
  uint8_t servo_max_deg() const { return static_cast<uint8_t>(v(kServoMaxDeg)); }
  uint8_t preset_deg(uint8_t look) const;  // look: protocol::Look
  uint16_t pan_settle_ms() const { return static_cast<uint16_t>(v(kPanSettleMs)); }
  int16_t max_output() const { return v(kMaxOutput); }

 private:
  int16_t v(uint8_t key) const { return values_[key - 1]; }
  bool servo_order_holds() const;

  int16_t values_[kKeyEnd - 1];
};

}  // namespace settings
