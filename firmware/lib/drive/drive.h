// Skid-steer drive: side targets -> per-port targets (mapping, trim, cap) -> ramped
// port outputs. Outputs are in AFMotor units, -255..255, + = FORWARD on that port.
#pragma once

#include <stdint.h>

#include "config.h"
#include "settings.h"

namespace drive {

class Drive {
 public:
  Drive() { reset(0); }

  // All targets and outputs to 0, motor test off; now_ms starts the ramp clock.
  void reset(uint32_t now_ms);

  // Sets the side targets [-255..255] (the caller has range-checked them); ends a motor
  // test. Outputs ramp towards the new targets from the next update().
  void set_sides(int16_t left, int16_t right);

  // Drives one port (0..3) directly at value [-255..255], every other port to 0.
  void set_motor_test(uint8_t port, int16_t value);

  // Every target and output to 0 at once, no ramp (STOP, e-stop, link watchdog).
  void stop_now();

  // Moves each output towards its target at settings.ramp_rate() [units/s] for the time
  // since the last update (or hold).
  void update(uint32_t now_ms, const settings::Settings& settings);

  // Keeps every output where it is: the time up to now_ms does not count as ramp time.
  void hold(uint32_t now_ms) { last_update_ms_ = now_ms; }

  // The output of port 0..3 as of the last update() [units].
  int16_t output(uint8_t port) const { return output_[port]; }

  int16_t target_left() const { return side_target_[settings::kLeft]; }
  int16_t target_right() const { return side_target_[settings::kRight]; }
  bool motor_test_active() const { return test_port_ < config::kMotorPorts; }

  // The sign of what a side is being driven with now (+1, 0, -1), for encoder ticks.
  int8_t side_direction(settings::Side side, const settings::Settings& settings) const;

  // The target of port 0..3 after mapping, trim and cap [units].
  int16_t port_target(uint8_t port, const settings::Settings& settings) const;

 private:
  // A side's target after trim and cap [units].
  int16_t side_target(settings::Side side, const settings::Settings& settings) const;
  // The target of port 0..3 given both sides' trimmed targets [units].
  int16_t port_target(uint8_t port, const int16_t side_targets[2],
                      const settings::Settings& settings) const;

  int16_t side_target_[2];  // [units] as commanded, before trim
  uint8_t test_port_;       // config::kMotorPorts when no motor test runs
  int16_t test_value_;      // [units]
  // Outputs in thousandths of a unit, so a slow ramp accumulates exactly: rate [units/s]
  // times elapsed [ms] is a step in thousandths of a unit.
  int32_t output_milli_[config::kMotorPorts];
  // The same in whole units, truncated towards zero: kept, since a 32-bit division costs
  // the Uno some 40 us and the outputs are read several times a pass.
  int16_t output_[config::kMotorPorts];
  uint32_t last_update_ms_;
};

}  // namespace drive
