// Settings: defaults (docs/protocol.md §7), ranges, and the servo-order invariant.
#include "../support/doctest_main.h"

#include "errors.h"
#include "messages.h"
#include "settings.h"

using namespace settings;

TEST_CASE("defaults are seed 002's robot") {
  const Settings s;
  CHECK(s.ramp_rate() == 600);
  CHECK(s.watchdog_ms() == 250);
  CHECK(s.trim_pct(kLeft) == 100);
  CHECK(s.trim_pct(kRight) == 100);
  CHECK(s.port_map(0) == kPortRight);  // M1
  CHECK(s.port_map(1) == kPortRight);  // M2
  CHECK(s.port_map(2) == kPortLeft);   // M3
  CHECK(s.port_map(3) == kPortLeft);   // M4
  CHECK(s.preset_deg(protocol::kLookCentre) == 115);
  CHECK(s.preset_deg(protocol::kLookLeft) == 170);
  CHECK(s.preset_deg(protocol::kLookRight) == 50);
  CHECK(s.pan_settle_ms() == 500);
  CHECK(s.max_output() == 255);
  CHECK(s.servo_min_deg() == 0);
  CHECK(s.servo_max_deg() == 180);
}

TEST_CASE("every key accepts its bounds and refuses one past them") {
  struct Bound { uint8_t key; int16_t lo; int16_t hi; };
  const Bound bounds[] = {
      {kRampRate, 1, 5000},  {kWatchdogMs, 50, 2000}, {kTrimLeftPct, 50, 150},
      {kTrimRightPct, 50, 150}, {kMapM1, 0, 4}, {kMapM2, 0, 4}, {kMapM3, 0, 4}, {kMapM4, 0, 4},
      {kPanSettleMs, 0, 5000}, {kMaxOutput, 1, 255},
  };
  for (const Bound& b : bounds) {
    INFO("key " << int(b.key));
    Settings s;
    int16_t before = 0;
    REQUIRE(s.get(b.key, &before) == protocol::kErrNone);
    CHECK(s.set(b.key, static_cast<int16_t>(b.lo - 1)) == protocol::kErrOutOfRange);
    CHECK(s.set(b.key, static_cast<int16_t>(b.hi + 1)) == protocol::kErrOutOfRange);
    int16_t after = 0;
    s.get(b.key, &after);
    CHECK(after == before);  // a refused value changes nothing
    CHECK(s.set(b.key, b.lo) == protocol::kErrNone);
    CHECK(s.set(b.key, b.hi) == protocol::kErrNone);
    s.get(b.key, &after);
    CHECK(after == b.hi);
  }
}

TEST_CASE("unknown keys") {
  Settings s;
  int16_t v = 0;
  CHECK(s.set(0, 1) == protocol::kErrBadKey);
  CHECK(s.set(kKeyEnd, 1) == protocol::kErrBadKey);
  CHECK(s.get(0, &v) == protocol::kErrBadKey);
  CHECK(s.get(200, &v) == protocol::kErrBadKey);
}

TEST_CASE("servo limits and presets keep min <= preset <= max") {
  Settings s;
  CHECK(s.set(kServoMinDeg, 60) == protocol::kErrOutOfRange);   // right preset is 50
  CHECK(s.set(kServoMaxDeg, 160) == protocol::kErrOutOfRange);  // left preset is 170
  CHECK(s.set(kPanRightDeg, 60) == protocol::kErrNone);
  CHECK(s.set(kServoMinDeg, 60) == protocol::kErrNone);
  CHECK(s.set(kPanCentreDeg, 59) == protocol::kErrOutOfRange);
  CHECK(s.set(kServoMaxDeg, 181) == protocol::kErrOutOfRange);
  CHECK(s.servo_min_deg() == 60);
}

TEST_CASE("reset restores every default") {
  Settings s;
  s.set(kRampRate, 1);
  s.set(kMapM3, kPortUnused);
  s.reset();
  CHECK(s.ramp_rate() == 600);
  CHECK(s.port_map(2) == kPortLeft);
}

TEST_CASE("port map helpers") {
  CHECK(port_side(kPortRightInverted) == kRight);
  CHECK(port_side(kPortLeftInverted) == kLeft);
  CHECK(port_inverted(kPortLeftInverted));
  CHECK_FALSE(port_inverted(kPortRight));
}
