// Status block layout (docs/protocol.md §3), telemetry schedule, encoder ticks.
#include "../support/doctest_main.h"

#include "../support/wire.h"
#include "messages.h"
#include "telemetry.h"

TEST_CASE("status block layout, little-endian, 34 bytes without encoders") {
  telemetry::Snapshot s = {};
  s.uptime_ms = 0x04030201;
  s.target_left = -2;
  s.target_right = 0x0102;
  s.output[0] = 255;
  s.output[3] = -255;
  s.servo_deg = 115;
  s.flags = 0x25;
  s.link_age_ms = 0xBEEF;
  s.frames_ok = 1;
  s.crc_errors = 2;
  s.framing_errors = 3;
  s.command_errors = 4;
  s.watchdog_trips = 5;
  s.rx_bytes = 0x11223344;
  uint8_t out[protocol::kStatusBlockEncodersLen];
  REQUIRE(telemetry::encode_status(s, out) == 34);
  const Bytes expect = from_hex(
      "01020304" "feff" "0201" "ff00" "0000" "0000" "01ff" "73" "25" "efbe"
      "0100" "0200" "0300" "0400" "0500" "44332211");
  CHECK(Bytes(out, out + 34) == expect);
}

TEST_CASE("status block with encoders is 42 bytes") {
  telemetry::Snapshot s = {};
  s.has_encoders = true;
  s.ticks_left = -1;
  s.ticks_right = 0x01020304;
  uint8_t out[protocol::kStatusBlockEncodersLen];
  REQUIRE(telemetry::encode_status(s, out) == 42);
  CHECK(Bytes(out + 34, out + 42) == from_hex("ffffffff04030201"));
}

TEST_CASE("schedule: every period, off when 0, no burst after a stall") {
  telemetry::Schedule t;
  CHECK_FALSE(t.on());
  CHECK_FALSE(t.due(1000));
  t.set_period(100, 0);
  CHECK(t.on());
  CHECK_FALSE(t.due(99));
  CHECK(t.due(100));
  CHECK_FALSE(t.due(150));
  CHECK(t.due(205));  // late by 5 ms: still on the 100 ms grid
  CHECK(t.due(300));
  CHECK(t.due(1000));  // a stall: one frame, then the grid restarts from now
  CHECK_FALSE(t.due(1099));
  CHECK(t.due(1100));
  t.set_period(0, 1100);
  CHECK_FALSE(t.due(5000));
}

TEST_CASE("odometer signs edges with the driven direction, and wraps") {
  telemetry::Odometer o;
  o.reset(65530, 10);
  o.update(4, 12, 1, -1);  // 10 edges left (across the wrap), 2 right
  CHECK(o.left() == 10);
  CHECK(o.right() == -2);
  o.update(6, 15, 0, 0);   // coasting: the last direction holds
  CHECK(o.left() == 12);
  CHECK(o.right() == -5);
  o.update(6, 15, -1, 1);
  o.update(9, 16, 0, 0);
  CHECK(o.left() == 9);
  CHECK(o.right() == -4);
}
