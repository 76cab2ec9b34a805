#include "drive.h"

namespace drive {

namespace {

int16_t clamp(int32_t value, int16_t limit) {
  if (value > limit) return limit;
  if (value < -limit) return static_cast<int16_t>(-limit);
  return static_cast<int16_t>(value);
}

}  // namespace

void Drive::reset(uint32_t now_ms) {
  side_target_[settings::kLeft] = 0;
  side_target_[settings::kRight] = 0;
  test_port_ = config::kMotorPorts;
  test_value_ = 0;
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) output_milli_[p] = output_[p] = 0;
  last_update_ms_ = now_ms;
}

void Drive::set_sides(int16_t left, int16_t right) {
  side_target_[settings::kLeft] = left;
  side_target_[settings::kRight] = right;
  test_port_ = config::kMotorPorts;
  test_value_ = 0;
}

void Drive::set_motor_test(uint8_t port, int16_t value) {
  side_target_[settings::kLeft] = 0;
  side_target_[settings::kRight] = 0;
  test_port_ = port;
  test_value_ = value;
}

void Drive::stop_now() {
  side_target_[settings::kLeft] = 0;
  side_target_[settings::kRight] = 0;
  test_port_ = config::kMotorPorts;
  test_value_ = 0;
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) output_milli_[p] = output_[p] = 0;
}

int16_t Drive::side_target(settings::Side side, const settings::Settings& settings) const {
  const int16_t target = side_target_[side];
  const int16_t trim = settings.trim_pct(side);
  if (target == 0 || trim == 100) return clamp(target, settings.max_output());
  return clamp(static_cast<int32_t>(target) * trim / 100, settings.max_output());
}

int16_t Drive::port_target(uint8_t port, const int16_t side_targets[2],
                           const settings::Settings& settings) const {
  if (motor_test_active()) return port == test_port_ ? clamp(test_value_, settings.max_output()) : 0;
  const settings::PortMap map = settings.port_map(port);
  if (map == settings::kPortUnused) return 0;
  const int16_t target = side_targets[settings::port_side(map)];
  return settings::port_inverted(map) ? static_cast<int16_t>(-target) : target;
}

int16_t Drive::port_target(uint8_t port, const settings::Settings& settings) const {
  const int16_t sides[2] = {side_target(settings::kLeft, settings),
                            side_target(settings::kRight, settings)};
  return port_target(port, sides, settings);
}

void Drive::update(uint32_t now_ms, const settings::Settings& settings) {
  const uint32_t elapsed_ms = now_ms - last_update_ms_;  // wraps correctly after 49 days
  last_update_ms_ = now_ms;
  // Cap the step so a stalled loop cannot overflow; 10 s is a full swing at any rate.
  const int32_t step = static_cast<int32_t>(settings.ramp_rate()) *
                       static_cast<int32_t>(elapsed_ms > 10000 ? 10000 : elapsed_ms);
  const int16_t sides[2] = {side_target(settings::kLeft, settings),
                            side_target(settings::kRight, settings)};
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) {
    const int32_t target = static_cast<int32_t>(port_target(p, sides, settings)) * 1000;
    int32_t& out = output_milli_[p];
    if (out == target) continue;
    if (out < target) {
      out = (target - out > step) ? out + step : target;
    } else {
      out = (out - target > step) ? out - step : target;
    }
    output_[p] = static_cast<int16_t>(out / 1000);  // truncates towards zero
  }
}

int8_t Drive::side_direction(settings::Side side, const settings::Settings& settings) const {
  int16_t sum = 0;
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) {
    const settings::PortMap map = settings.port_map(p);
    if (map == settings::kPortUnused || settings::port_side(map) != side) continue;
    sum = static_cast<int16_t>(sum + (settings::port_inverted(map) ? -output(p) : output(p)));
  }
  return sum > 0 ? 1 : (sum < 0 ? -1 : 0);
}

}  // namespace drive
