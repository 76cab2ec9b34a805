// Drive: mapping, trim and cap, and the exact shape of the ramps.
#include "../support/doctest_main.h"

#include "drive.h"

using drive::Drive;
using namespace settings;

TEST_CASE("boot: every output 0") {
  Drive d;
  Settings s;
  d.update(1000, s);
  for (uint8_t p = 0; p < 4; ++p) CHECK(d.output(p) == 0);
}

TEST_CASE("ramp: 600 units/s reaches 255 in 425 ms, linearly") {
  Drive d;
  Settings s;
  d.reset(0);
  d.set_sides(255, 255);
  d.update(10, s);
  CHECK(d.output(0) == 6);  // 600 units/s * 10 ms
  d.update(100, s);
  CHECK(d.output(0) == 60);
  d.update(424, s);
  CHECK(d.output(0) == 254);
  d.update(425, s);
  CHECK(d.output(0) == 255);
  d.update(2000, s);
  CHECK(d.output(0) == 255);  // holds the target
}

TEST_CASE("hold: the held time is not ramp time, so nothing jumps after it") {
  Drive d;
  Settings s;
  d.reset(0);
  d.set_sides(255, 255);
  d.hold(50);
  CHECK(d.output(0) == 0);
  d.update(60, s);
  CHECK(d.output(0) == 6);  // 10 ms of ramp since the hold, not 60
}

TEST_CASE("ramp: slow rates accumulate exactly (no lost fractions)") {
  Drive d;
  Settings s;
  s.set(kRampRate, 3);  // 3 units/s: one unit every 333.3 ms
  d.reset(0);
  d.set_sides(10, 10);
  for (uint32_t t = 1; t <= 1000; ++t) d.update(t, s);  // 1000 passes of 1 ms
  CHECK(d.output(0) == 3);
}

TEST_CASE("ramp: a reversal passes through zero at the same rate") {
  Drive d;
  Settings s;
  s.set(kRampRate, 1000);
  d.reset(0);
  d.set_sides(100, 100);
  d.update(100, s);
  CHECK(d.output(0) == 100);
  d.set_sides(-100, -100);
  d.update(150, s);
  CHECK(d.output(0) == 50);
  d.update(200, s);
  CHECK(d.output(0) == 0);
  d.update(250, s);
  CHECK(d.output(0) == -50);
  d.update(300, s);
  CHECK(d.output(0) == -100);
}

TEST_CASE("no command makes a wheel jump: steps never exceed rate * dt") {
  Drive d;
  Settings s;
  d.reset(0);
  const int16_t targets[] = {255, -255, 40, -10, 0, 255};
  int16_t previous = 0;
  uint32_t t = 0;
  for (int16_t target : targets) {
    d.set_sides(target, target);
    for (int i = 0; i < 300; ++i) {
      t += 3;
      d.update(t, s);
      const int step = d.output(0) - previous;
      CHECK(step <= 2);  // 600 units/s * 3 ms = 1.8 units
      CHECK(step >= -2);
      previous = d.output(0);
    }
  }
}

TEST_CASE("mapping: seed wiring, right = M1+M2, left = M3+M4") {
  Drive d;
  Settings s;
  d.set_sides(-80, 120);
  CHECK(d.port_target(0, s) == 120);
  CHECK(d.port_target(1, s) == 120);
  CHECK(d.port_target(2, s) == -80);
  CHECK(d.port_target(3, s) == -80);
}

TEST_CASE("mapping: inverted and unused ports") {
  Drive d;
  Settings s;
  s.set(kMapM1, kPortLeftInverted);
  s.set(kMapM4, kPortUnused);
  d.set_sides(100, 50);
  CHECK(d.port_target(0, s) == -100);
  CHECK(d.port_target(1, s) == 50);
  CHECK(d.port_target(2, s) == 100);
  CHECK(d.port_target(3, s) == 0);
}

TEST_CASE("trim scales a side and the cap clamps every port") {
  Drive d;
  Settings s;
  s.set(kTrimLeftPct, 90);
  s.set(kTrimRightPct, 150);
  d.set_sides(200, 200);
  CHECK(d.port_target(2, s) == 180);  // left 200 * 90 %
  CHECK(d.port_target(0, s) == 255);  // right 300 clamped to 255
  s.set(kMaxOutput, 150);
  CHECK(d.port_target(2, s) == 150);
  d.set_sides(-200, -200);
  CHECK(d.port_target(0, s) == -150);
}

TEST_CASE("stop_now: outputs to zero at once") {
  Drive d;
  Settings s;
  d.reset(0);
  d.set_sides(255, -255);
  d.update(1000, s);
  CHECK(d.output(0) == -255);
  d.stop_now();
  CHECK(d.output(0) == 0);
  CHECK(d.output(2) == 0);
  d.update(1001, s);
  CHECK(d.output(0) == 0);
}

TEST_CASE("motor test drives one port, unmapped, and DRIVE ends it") {
  Drive d;
  Settings s;
  s.set(kTrimRightPct, 50);
  d.reset(0);
  d.set_motor_test(1, 200);
  CHECK(d.motor_test_active());
  d.update(1000, s);
  CHECK(d.output(0) == 0);
  CHECK(d.output(1) == 200);  // no trim, no mapping
  CHECK(d.output(2) == 0);
  d.set_sides(0, 0);
  CHECK_FALSE(d.motor_test_active());
  d.update(2000, s);
  CHECK(d.output(1) == 0);
}

TEST_CASE("side direction follows the mapped outputs") {
  Drive d;
  Settings s;
  s.set(kMapM3, kPortLeftInverted);
  s.set(kMapM4, kPortLeftInverted);
  d.reset(0);
  d.set_sides(100, -100);
  d.update(1000, s);
  CHECK(d.output(2) == -100);
  CHECK(d.side_direction(kLeft, s) == 1);
  CHECK(d.side_direction(kRight, s) == -1);
}
