// The whole firmware on a fake board, as timelines with fake time: every command, every
// error code, the link watchdog, and what garbage on the wire may (not) do.
#include "../support/doctest_main.h"

#include "../support/rig.h"
#include "errors.h"

using namespace protocol;

namespace {

Bytes drive_body(int16_t left, int16_t right) { return cat(i16(left), i16(right)); }

// The status block of a STATUS_INFO reply.
Bytes status_of(Rig& rig) {
  const std::vector<Sent> r = rig.command(kCmdStatus);
  REQUIRE(r.size() == 1);
  REQUIRE(r[0].type == kRepStatusInfo);
  return r[0].body;
}

int16_t status_i16(const Bytes& s, size_t at) {
  return static_cast<int16_t>(s[at] | (s[at + 1] << 8));
}

bool any_motor_moved(const FakeHardware& hw) {
  for (const MotorWrite& w : hw.motor_writes) {
    if (w.value != 0) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("boot: motors released, servo centred, BOOT event with the reset cause") {
  Rig rig(kCapSimulated, 0x08, false);
  for (uint8_t p = 0; p < 4; ++p) CHECK(rig.hw.motor[p] == 0);
  CHECK(rig.hw.motor_writes.size() == 4);
  CHECK(rig.hw.servo == 115);
  const std::vector<Sent> sent = rig.take();
  REQUIRE(sent.size() == 1);
  CHECK(sent[0].type == kRepEvent);
  CHECK(sent[0].seq == 0);
  CHECK(sent[0].body == Bytes({kEventBoot, 0x08, 0, 0}));
  CHECK_FALSE(rig.fw.safety().link_ok());
}

TEST_CASE("no motion before the first HELLO: a rebooted board ignores stale DRIVEs") {
  Rig rig(kCapSimulated | kCapMotorTest, 0, false);
  rig.take();
  CHECK(nak_of(rig.command(kCmdDrive, drive_body(100, 100))) == Bytes({kCmdDrive, kErrNoSession, 0}));
  CHECK(nak_of(rig.command(kCmdMotorTest, cat({0}, i16(100)))) ==
        Bytes({kCmdMotorTest, kErrNoSession, 0}));
  CHECK(rig.command_acked(kCmdPing));  // the rest of the protocol works
  CHECK(rig.command_acked(kCmdLook, {kLookLeft}));
  rig.at(300);
  CHECK_FALSE(any_motor_moved(rig.hw));
  rig.command(kCmdHello, {1});
  CHECK(rig.command_acked(kCmdDrive, drive_body(100, 100)));
  rig.at(400);
  CHECK(rig.hw.motor[0] == 60);
}

TEST_CASE("HELLO reports protocol, firmware version and capabilities") {
  Rig rig(kCapSimulated | kCapMotorTest, 0x01, false);
  rig.take();
  const std::vector<Sent> r = rig.command(kCmdHello, {1});
  REQUIRE(r.size() == 1);
  CHECK(r[0].type == kRepHelloInfo);
  CHECK(r[0].seq == 1);
  // capabilities: the board's SIMULATED | MOTOR_TEST, and the core's GOODBYE
  CHECK(r[0].body == Bytes({1, 0, 1, 0, 0x1A, 0x00, 0x01, 48}));
}

TEST_CASE("PING is acknowledged and feeds the watchdog") {
  Rig rig;
  rig.take();
  CHECK(acked(rig.command(kCmdPing), kCmdPing, 1));
  CHECK(rig.fw.safety().link_ok());
}

TEST_CASE("DRIVE: acknowledged, then the outputs ramp to the mapped targets") {
  Rig rig;
  rig.take();
  CHECK(acked(rig.command(kCmdDrive, drive_body(-120, 240)), kCmdDrive, 1));
  CHECK(rig.hw.motor[0] == 0);  // no jump
  rig.at(100);                  // 600 units/s for 100 ms
  CHECK(rig.hw.motor[0] == 60);
  CHECK(rig.hw.motor[1] == 60);
  CHECK(rig.hw.motor[2] == -60);
  CHECK(rig.hw.motor[3] == -60);
  rig.at(200);  // keep the link alive
  rig.command(kCmdPing);
  rig.at(400);
  CHECK(rig.hw.motor[0] == 240);
  CHECK(rig.hw.motor[2] == -120);
  const Bytes s = status_of(rig);
  CHECK(status_i16(s, 4) == -120);
  CHECK(status_i16(s, 6) == 240);
  CHECK(status_i16(s, 8) == 240);
  CHECK(status_i16(s, 12) == -120);
}

TEST_CASE("DRIVE out of range: NAK naming the field, nothing moves") {
  Rig rig;
  rig.take();
  CHECK(nak_of(rig.command(kCmdDrive, drive_body(256, 0))) == Bytes({kCmdDrive, kErrOutOfRange, 0}));
  CHECK(nak_of(rig.command(kCmdDrive, drive_body(0, -256))) == Bytes({kCmdDrive, kErrOutOfRange, 1}));
  rig.at(500);
  CHECK_FALSE(any_motor_moved(rig.hw));
  CHECK(rig.fw.counters().command_errors == 2);
}

TEST_CASE("every command with a wrong body length: BAD_LENGTH with the expected length") {
  const uint8_t commands[] = {kCmdHello, kCmdPing,      kCmdDrive,     kCmdStop,
                              kCmdEstop, kCmdEstopClear, kCmdPan,      kCmdLook,
                              kCmdConfigSet, kCmdConfigGet, kCmdStatus, kCmdTelemetry,
                              kCmdMotorTest, kCmdConfigReset, kCmdBye};
  for (uint8_t type : commands) {
    INFO("type " << int(type));
    Rig rig;
    rig.take();
    const uint8_t expected = command_body_length(type);
    const Bytes too_long(expected + 1, 0x01);
    CHECK(nak_of(rig.command(type, too_long)) == Bytes({type, kErrBadLength, expected}));
    if (expected > 0) {
      const Bytes too_short(expected - 1, 0x01);
      CHECK(nak_of(rig.command(type, too_short)) == Bytes({type, kErrBadLength, expected}));
    }
    rig.at(300);
    CHECK_FALSE(any_motor_moved(rig.hw));
  }
}

TEST_CASE("unknown types, including replies sent the wrong way: UNKNOWN_TYPE") {
  Rig rig;
  rig.take();
  CHECK(nak_of(rig.command(0x3F)) == Bytes({0x3F, kErrUnknownType, 0}));
  CHECK(nak_of(rig.command(kRepAck, {kCmdDrive, 0})) == Bytes({kRepAck, kErrUnknownType, 0}));
  CHECK(nak_of(rig.command(0x00)) == Bytes({0x00, kErrUnknownType, 0}));
}

TEST_CASE("STOP: every output to zero at once, no ramp") {
  Rig rig;
  rig.take();
  rig.command(kCmdDrive, drive_body(200, 200));
  rig.at(200);
  REQUIRE(rig.hw.motor[0] == 120);
  const size_t writes_before = rig.hw.motor_writes.size();
  CHECK(acked(rig.command(kCmdStop), kCmdStop, 2));
  for (uint8_t p = 0; p < 4; ++p) CHECK(rig.hw.motor[p] == 0);
  // Written in the same pass, at the same fake time as the STOP arrived.
  for (size_t i = writes_before; i < rig.hw.motor_writes.size(); ++i) {
    CHECK(rig.hw.motor_writes[i].at_ms == 200);
  }
  rig.at(400);
  CHECK(rig.hw.motor[0] == 0);
}

TEST_CASE("STOP ahead of anything queued: DRIVE then STOP in one batch never moves") {
  Rig rig;
  rig.take();
  rig.at(100);
  rig.hw.receive(frame(1, kCmdDrive, drive_body(255, 255)));
  rig.hw.receive(frame(2, kCmdStop));
  rig.at(150);  // 50 ms of ramp would be 30 units had the DRIVE survived the pass
  CHECK_FALSE(any_motor_moved(rig.hw));
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 2);
  CHECK(r[1].body == Bytes({kCmdStop, 0}));
}

TEST_CASE("a STOP right behind a DRIVE wins though millis() ticks before it is in") {
  // DRIVE then STOP in one write: the STOP's 6 bytes need 521 us of line after the DRIVE,
  // and millis() may tick meanwhile; a fast ramp would then make its first 5-unit step.
  Rig rig;
  rig.take();
  rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(5000)));  // 5 units a ms
  rig.at(100);
  const Bytes stop = frame(9, kCmdStop);
  rig.hw.receive(frame(8, kCmdDrive, drive_body(255, 255)));
  rig.at_us(100900);  // the DRIVE is read at 100.9 ms
  rig.hw.receive(Bytes(stop.begin(), stop.begin() + 2));
  rig.at_us(101000);  // millis() ticks 100 us later, the STOP still on the line
  rig.hw.receive(Bytes(stop.begin() + 2, stop.end()));
  rig.at_us(101450);  // the STOP is in
  rig.run_until(200);
  CHECK_FALSE(any_motor_moved(rig.hw));
  CHECK(rig.fw.drive().target_left() == 0);
}

TEST_CASE("the STOP guard holds in the very pass that reads the DRIVE, time passing in it") {
  Rig rig;
  rig.take();
  rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(5000)));
  rig.at_us(100950);
  rig.hw.now_us_step = 40;  // micros() moves on while the pass runs, as on the Uno
  rig.hw.receive(frame(8, kCmdDrive, drive_body(255, 255)));
  rig.at_us(101000);  // millis() has ticked since the last pass: a step would be due
  CHECK(rig.hw.motor[0] == 0);
  rig.hw.now_us_step = 0;
  rig.send(frame(9, kCmdStop));
  rig.run_until(200);
  CHECK_FALSE(any_motor_moved(rig.hw));
}

TEST_CASE("the STOP guard delays a DRIVE by well under a millisecond") {
  Rig rig;
  rig.take();
  rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(5000)));
  rig.at(100);
  rig.hw.receive(frame(8, kCmdDrive, drive_body(255, 255)));
  rig.at_us(100900);
  rig.at_us(101000);
  CHECK(rig.hw.motor[0] == 0);   // held: a STOP sent right behind could still be coming
  rig.at_us(101700);             // the guard is over: the ramp starts from here
  rig.at_us(102000);
  CHECK(rig.hw.motor[0] == 5);
}

TEST_CASE("ESTOP latches: DRIVE and MOTOR_TEST refused until ESTOP_CLEAR") {
  Rig rig;
  rig.take();
  rig.command(kCmdDrive, drive_body(100, 100));
  rig.at(100);
  REQUIRE(rig.hw.motor[0] == 60);
  const std::vector<Sent> r = rig.command(kCmdEstop);
  REQUIRE(r.size() == 2);
  CHECK(r[0].type == kRepEvent);
  CHECK(r[0].body[0] == kEventEstopLatched);
  CHECK(r[1].type == kRepAck);
  CHECK(rig.hw.motor[0] == 0);
  CHECK(nak_of(rig.command(kCmdDrive, drive_body(50, 50))) == Bytes({kCmdDrive, kErrEstopActive, 0}));
  CHECK(nak_of(rig.command(kCmdMotorTest, cat({0}, i16(50)))) ==
        Bytes({kCmdMotorTest, kErrEstopActive, 0}));
  CHECK((status_of(rig)[17] & kFlagEstop) != 0);
  rig.at(200);
  CHECK(rig.hw.motor[0] == 0);
  CHECK(rig.command_acked(kCmdEstopClear));
  CHECK(rig.hw.motor[0] == 0);  // clearing does not restart anything
  CHECK(rig.command_acked(kCmdDrive, drive_body(50, 50)));
  rig.at(300);
  CHECK(rig.hw.motor[0] == 50);
}

TEST_CASE("PAN: servo moves at once, PAN_SETTLED 500 ms later") {
  Rig rig;
  rig.take();
  rig.at(1000);
  rig.take();  // the LINK_LOST of the idle second
  CHECK(acked(rig.command(kCmdPan, {90}), kCmdPan, 1));
  CHECK(rig.hw.servo == 90);
  CHECK((status_of(rig)[17] & kFlagPanSettled) == 0);
  rig.at(1300);
  rig.command(kCmdPing);  // keep the link alive
  rig.at(1499);
  CHECK(rig.take().empty());
  rig.at(1500);
  const std::vector<Sent> e = rig.take();
  REQUIRE(e.size() == 1);
  CHECK(e[0].type == kRepEvent);
  CHECK(e[0].body == Bytes({kEventPanSettled, 90, 0, 0}));
  CHECK((status_of(rig)[17] & kFlagPanSettled) != 0);
}

TEST_CASE("PAN outside the configured servo limits: OUT_OF_RANGE, servo untouched") {
  Rig rig;
  rig.take();
  rig.command(kCmdConfigSet, cat({settings::kServoMaxDeg}, i16(175)));
  CHECK(nak_of(rig.command(kCmdPan, {176})) == Bytes({kCmdPan, kErrOutOfRange, 0}));
  CHECK(nak_of(rig.command(kCmdPan, {255})) == Bytes({kCmdPan, kErrOutOfRange, 0}));
  CHECK(rig.hw.servo == 115);
  CHECK(rig.command_acked(kCmdPan, {175}));
}

TEST_CASE("LOOK: the seed's presets, configurable, and an unknown preset") {
  Rig rig;
  rig.take();
  rig.command(kCmdLook, {kLookRight});
  CHECK(rig.hw.servo == 50);
  rig.command(kCmdLook, {kLookLeft});
  CHECK(rig.hw.servo == 170);
  rig.command(kCmdLook, {kLookCentre});
  CHECK(rig.hw.servo == 115);
  rig.command(kCmdConfigSet, cat({settings::kPanLeftDeg}, i16(160)));
  rig.command(kCmdLook, {kLookLeft});
  CHECK(rig.hw.servo == 160);
  CHECK(nak_of(rig.command(kCmdLook, {3})) == Bytes({kCmdLook, kErrOutOfRange, 0}));
}

TEST_CASE("CONFIG_SET / CONFIG_GET / CONFIG_RESET") {
  Rig rig;
  rig.take();
  CHECK(acked(rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(1200))), kCmdConfigSet, 1));
  std::vector<Sent> r = rig.command(kCmdConfigGet, {settings::kRampRate});
  REQUIRE(r.size() == 1);
  CHECK(r[0].type == kRepConfigValue);
  CHECK(r[0].body == cat({settings::kRampRate}, i16(1200)));
  CHECK(nak_of(rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(0)))) ==
        Bytes({kCmdConfigSet, kErrOutOfRange, 1}));
  CHECK(nak_of(rig.command(kCmdConfigSet, cat({77}, i16(1)))) == Bytes({kCmdConfigSet, kErrBadKey, 77}));
  CHECK(nak_of(rig.command(kCmdConfigGet, {0})) == Bytes({kCmdConfigGet, kErrBadKey, 0}));
  CHECK(rig.command_acked(kCmdConfigReset));
  r = rig.command(kCmdConfigGet, {settings::kRampRate});
  CHECK(r[0].body == cat({settings::kRampRate}, i16(600)));
}

TEST_CASE("MAX_OUTPUT 0 is refused: a DRIVE is never ACKed while nothing can move") {
  Rig rig;
  rig.take();
  CHECK(nak_of(rig.command(kCmdConfigSet, cat({settings::kMaxOutput}, i16(0)))) ==
        Bytes({kCmdConfigSet, kErrOutOfRange, 1}));
  CHECK(rig.fw.settings().max_output() == 255);
  CHECK(rig.command_acked(kCmdConfigSet, cat({settings::kMaxOutput}, i16(1))));
  CHECK(rig.command_acked(kCmdDrive, drive_body(100, 100)));
  rig.at(100);
  CHECK(rig.hw.motor[0] == 1);
}

TEST_CASE("a configured ramp rate and trim shape the next DRIVE") {
  Rig rig;
  rig.take();
  rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(2000)));
  rig.command(kCmdConfigSet, cat({settings::kTrimRightPct}, i16(80)));
  rig.command(kCmdDrive, drive_body(100, 100));
  rig.at(25);
  CHECK(rig.hw.motor[0] == 50);  // 2000 units/s * 25 ms
  rig.at(100);
  CHECK(rig.hw.motor[0] == 80);   // right trimmed to 80 %
  CHECK(rig.hw.motor[2] == 100);
}

TEST_CASE("TELEMETRY: one status block per period; refused outside 20..5000 ms") {
  Rig rig;
  rig.take();
  CHECK(nak_of(rig.command(kCmdTelemetry, {19, 0})) == Bytes({kCmdTelemetry, kErrOutOfRange, 0}));
  CHECK(nak_of(rig.command(kCmdTelemetry, {0x89, 0x13})) == Bytes({kCmdTelemetry, kErrOutOfRange, 0}));
  CHECK(rig.command_acked(kCmdTelemetry, {100, 0}));
  int frames = 0;
  uint8_t last_seq = 0;
  for (uint32_t t = 1; t <= 1000; ++t) {
    rig.at(t);
    std::vector<Sent> sent = rig.take();
    if (t % 200 == 0) rig.command(kCmdPing);  // its reply is taken with it
    for (const Sent& s : sent) {
      if (s.type != kRepTelemetry) continue;
      CHECK(s.body.size() == kStatusBlockLen);
      CHECK((s.body[17] & kFlagTelemetryOn) != 0);
      if (frames > 0) CHECK(s.seq == static_cast<uint8_t>(last_seq + 1));
      last_seq = s.seq;
      ++frames;
    }
  }
  CHECK(frames == 10);
  rig.command(kCmdTelemetry, {0, 0});
  rig.run_until(1200);
  for (const Sent& s : rig.take()) CHECK(s.type != kRepTelemetry);
}

TEST_CASE("telemetry never waits for transmit room: a frame that does not fit is skipped") {
  Rig rig;
  rig.take();
  rig.command(kCmdTelemetry, {20, 0});
  rig.hw.tx_room = 10;
  rig.run_until(100);
  CHECK(rig.take().empty());
  rig.hw.tx_room = 64;
  rig.run_until(120);
  CHECK(rig.take().size() == 1);
}

TEST_CASE("MOTOR_TEST drives one port; its ranges; DRIVE ends it") {
  Rig rig;
  rig.take();
  CHECK(nak_of(rig.command(kCmdMotorTest, cat({4}, i16(10)))) == Bytes({kCmdMotorTest, kErrOutOfRange, 0}));
  CHECK(nak_of(rig.command(kCmdMotorTest, cat({0}, i16(300)))) == Bytes({kCmdMotorTest, kErrOutOfRange, 1}));
  CHECK(rig.command_acked(kCmdMotorTest, cat({2}, i16(-150))));
  rig.at(240);
  CHECK(rig.hw.motor[2] == -144);
  CHECK(rig.hw.motor[0] == 0);
  CHECK(rig.hw.motor[3] == 0);
  CHECK((status_of(rig)[17] & kFlagMotorTest) != 0);
  rig.command(kCmdDrive, drive_body(0, 0));
  rig.at(480);
  CHECK(rig.hw.motor[2] == 0);
}

TEST_CASE("link watchdog: silence stops a driving robot within the timeout, and says so") {
  Rig rig;
  rig.take();
  rig.at(1000);
  const uint16_t trips_before = rig.fw.safety().trips();  // the idle second since HELLO
  rig.command(kCmdDrive, drive_body(200, 200));  // the last frame, at t = 1000 ms
  rig.run_until(1248);
  CHECK(rig.hw.motor[0] != 0);
  rig.take();
  rig.at(1249);  // 1 ms early (config::kWatchdogEarlyUs): stopped within the 250 ms
  for (uint8_t p = 0; p < 4; ++p) CHECK(rig.hw.motor[p] == 0);
  const std::vector<Sent> e = rig.take();
  REQUIRE(e.size() == 1);
  CHECK(e[0].body[0] == kEventLinkLost);
  CHECK(status_i16(e[0].body, 2) == 249);
  const Bytes s = status_of(rig);
  CHECK((s[17] & kFlagWatchdogStopped) != 0);
  CHECK(status_i16(s, 28) == trips_before + 1);  // trips
  // A heartbeat revives the link but never the stale targets.
  rig.at(1400);
  rig.command(kCmdPing);
  rig.at(1600);
  CHECK(rig.hw.motor[0] == 0);
  rig.command(kCmdDrive, drive_body(60, 60));
  CHECK((status_of(rig)[17] & kFlagWatchdogStopped) == 0);
  rig.at(1700);
  CHECK(rig.hw.motor[0] == 60);
}

TEST_CASE("BYE: a normal end stops the robot at once and the silence after it is no trip") {
  Rig rig;
  rig.take();
  rig.command(kCmdTelemetry, i16(100));
  rig.command(kCmdDrive, drive_body(200, 200));
  rig.at(200);
  rig.command(kCmdPing);
  rig.at(300);
  CHECK(rig.hw.motor[0] != 0);
  const uint16_t trips_before = rig.fw.safety().trips();
  rig.take();
  CHECK(rig.command_acked(kCmdBye));
  for (uint8_t p = 0; p < 4; ++p) CHECK(rig.hw.motor[p] == 0);  // no ramp down
  rig.take();
  rig.at(5000);  // the companion is gone: long silence
  CHECK(rig.take().empty());  // no LINK_LOST, no telemetry
  CHECK(rig.fw.safety().trips() == trips_before);
  CHECK_FALSE(rig.fw.safety().watchdog_stopped());
  // the next session starts with a HELLO; until then no motion
  CHECK(nak_of(rig.command(kCmdDrive, drive_body(100, 100))) ==
        Bytes({kCmdDrive, kErrNoSession, 0}));
  rig.command(kCmdHello, {1});
  CHECK(rig.command_acked(kCmdDrive, drive_body(100, 100)));
  const Bytes s = status_of(rig);
  CHECK((s[17] & kFlagWatchdogStopped) == 0);
  CHECK(status_i16(s, 28) == trips_before);
}

TEST_CASE("without BYE the same silence is a watchdog trip (what BYE spares a normal end)") {
  Rig rig;
  rig.take();
  rig.command(kCmdDrive, drive_body(200, 200));
  const uint16_t trips_before = rig.fw.safety().trips();
  rig.at(5000);
  CHECK(rig.fw.safety().trips() == trips_before + 1);
  CHECK(rig.fw.safety().watchdog_stopped());
}

TEST_CASE("link watchdog: the stop comes within WATCHDOG_MS however far millis() lags") {
  // On the Uno millis() counts 1.024-ms timer overflows and skips a value now and then to
  // catch up, so it can lag micros() by up to 2 ms: a whole-millisecond check then trips
  // late. Here millis() falls 1.9 ms behind just after the last frame (it stands still).
  Rig rig;
  rig.take();
  rig.at(1000);
  rig.command(kCmdDrive, drive_body(200, 200));  // the last frame, read at 1000.000 ms
  uint32_t stopped_at_us = 0;
  bool moving = false;
  for (uint32_t us = 1000100; us <= 1260000 && stopped_at_us == 0; us += 100) {
    rig.hw.now = us < 1001900 ? 1000 : (us - 1900) / 1000;
    rig.hw.now_us_extra = us - rig.hw.now * 1000;
    rig.fw.poll();
    moving |= rig.hw.motor[0] != 0;
    if (moving && rig.hw.motor[0] == 0) stopped_at_us = us;
  }
  CHECK(stopped_at_us >= 1250000 - config::kWatchdogEarlyUs);
  CHECK(stopped_at_us <= 1250000);
}

TEST_CASE("link watchdog honours a configured timeout") {
  Rig rig;
  rig.take();
  rig.command(kCmdConfigSet, cat({settings::kWatchdogMs}, i16(100)));
  rig.command(kCmdDrive, drive_body(100, 100));
  rig.run_until(98);
  CHECK(rig.hw.motor[0] != 0);
  rig.at(99);
  CHECK(rig.hw.motor[0] == 0);
}

TEST_CASE("a heartbeat every 100 ms keeps a driving robot going") {
  Rig rig;
  rig.take();
  rig.command(kCmdDrive, drive_body(100, 100));
  for (uint32_t t = 100; t <= 5000; t += 100) {
    rig.run_until(t);
    rig.command(kCmdPing);
  }
  CHECK(rig.hw.motor[0] == 100);
  CHECK(rig.fw.safety().trips() == 0);
}

TEST_CASE("garbage and corrupted frames move nothing and do not feed the watchdog") {
  Rig rig(kCapSimulated | kCapMotorTest, 0, false);
  rig.take();
  Bytes bad_crc = frame(1, kCmdDrive, drive_body(200, 200));
  bad_crc[3] ^= 0x40;
  rig.send(bad_crc);
  std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 1);
  CHECK(r[0].seq == 0);
  CHECK(r[0].body == Bytes({0, kErrBadCrc, 0}));
  rig.send({0x05, 0x01, 0x02, 0x00});  // COBS code past the end
  CHECK(nak_of(rig.take()) == Bytes({0, kErrBadCobs, 0}));
  rig.send({0x01, 0x00});  // decodes to nothing: too short
  CHECK(nak_of(rig.take()) == Bytes({0, kErrFrameTooShort, 0}));
  rig.send(Bytes(100, 0x42));
  CHECK(nak_of(rig.take()) == Bytes({0, kErrFrameTooLong, 0}));
  rig.send({0x00});
  CHECK_FALSE(rig.fw.safety().link_ok());
  rig.at(1000);
  CHECK_FALSE(any_motor_moved(rig.hw));
  CHECK(rig.fw.counters().crc_errors == 1);
  CHECK(rig.fw.counters().framing_errors == 3);
  CHECK(rig.fw.counters().frames_ok == 0);
  // ... and the link recovers at once.
  REQUIRE(rig.command(kCmdHello, {1}).size() == 1);
  CHECK(rig.command_acked(kCmdDrive, drive_body(10, 10)));
  rig.at(1100);
  CHECK(rig.hw.motor[0] == 10);
}

TEST_CASE("a frame cut short by garbage is lost, the next one works") {
  Rig rig;
  rig.take();
  const Bytes drive = frame(1, kCmdDrive, drive_body(90, 90));
  Bytes cut(drive.begin(), drive.begin() + 5);
  rig.send(cat(cat(cut, {0x13, 0x37}), {0x00}));
  rig.send(frame(2, kCmdPing));
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 2);
  CHECK(r[0].seq == 0);
  CHECK(r[0].type == kRepNak);
  CHECK(acked({r[1]}, kCmdPing, 2));
  rig.at(200);
  CHECK_FALSE(any_motor_moved(rig.hw));
}

TEST_CASE("frame-level NAKs are dropped rather than waited for") {
  Rig rig;
  rig.take();
  rig.hw.tx_room = 4;
  rig.send({0x05, 0x01, 0x00});
  CHECK(rig.take().empty());
  CHECK(rig.fw.counters().framing_errors == 1);
}

TEST_CASE("a retried command (same seq, type and body) is acknowledged, not executed twice") {
  Rig rig;
  rig.take();
  rig.send(frame(5, kCmdDrive, drive_body(100, 100)));
  CHECK(acked(rig.take(), kCmdDrive, 5));
  rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(1)));  // seq 1: remembered now
  rig.send(frame(6, kCmdMotorTest, cat({2}, i16(50))));
  rig.take();
  rig.send(frame(6, kCmdMotorTest, cat({2}, i16(50))));  // a retry
  std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 1);
  CHECK(r[0].body == Bytes({kCmdMotorTest, kAckDuplicate}));
  // A new seq executes; HELLO forgets the remembered command.
  rig.send(frame(7, kCmdDrive, drive_body(30, 30)));
  CHECK(rig.fw.drive().target_left() == 30);
  rig.send(frame(8, kCmdHello, {1}));
  rig.take();
  rig.send(frame(7, kCmdDrive, drive_body(30, 30)));
  CHECK(acked(rig.take(), kCmdDrive, 7));
}

TEST_CASE("every command that changes state has a body short enough to be remembered") {
  for (uint8_t type = 0x01; type <= 0x3F; ++type) {
    const uint8_t len = command_body_length(type);
    if (len == kVariableLength || type == kCmdHello || type == kCmdStatus ||
        type == kCmdConfigGet) {
      continue;
    }
    INFO("type " << int(type));
    CHECK(len <= app::kRememberedBody);
  }
}

TEST_CASE("same seq and type but another body is a new command, executed") {
  // A companion that restarted its numbering (or another companion) may reuse the last
  // seq: only an identical packet is a retry.
  Rig rig;
  rig.take();
  rig.send(frame(5, kCmdDrive, drive_body(100, 100)));
  rig.take();
  rig.send(frame(5, kCmdDrive, drive_body(-100, -100)));
  CHECK(acked(rig.take(), kCmdDrive, 5));
  CHECK(rig.fw.drive().target_left() == -100);
  rig.send(frame(5, kCmdDrive, drive_body(-100, -100)));  // now that one is retried
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 1);
  CHECK(r[0].body == Bytes({kCmdDrive, kAckDuplicate}));
  rig.send(frame(9, kCmdConfigSet, cat({settings::kRampRate}, i16(1200))));
  rig.send(frame(9, kCmdConfigSet, cat({settings::kTrimLeftPct}, i16(90))));
  CHECK(rig.fw.settings().ramp_rate() == 1200);
  CHECK(rig.fw.settings().trim_pct(settings::kLeft) == 90);
}

TEST_CASE("a retried STOP is executed again anyway") {
  Rig rig;
  rig.take();
  rig.send(frame(9, kCmdStop));
  rig.take();
  rig.send(frame(10, kCmdDrive, drive_body(100, 100)));
  rig.send(frame(10, kCmdStop));  // other type: not a duplicate
  rig.send(frame(10, kCmdStop));  // a retry of that STOP
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 3);
  CHECK(r[2].body == Bytes({kCmdStop, kAckDuplicate}));
  CHECK(rig.fw.drive().target_left() == 0);
}

TEST_CASE("status counts received bytes and valid frames") {
  Rig rig(kCapSimulated, 0, false);
  rig.take();
  const Bytes ping = frame(1, kCmdPing);
  rig.send(ping);
  rig.take();
  const Bytes s = status_of(rig);
  const uint32_t rx = s[30] | (s[31] << 8) | (s[32] << 16) | (uint32_t(s[33]) << 24);
  CHECK(rx == ping.size() + frame(2, kCmdStatus).size());
  CHECK(status_i16(s, 20) == 2);
}

TEST_CASE("with encoders the status block carries signed ticks") {
  Rig rig(kCapSimulated | kCapEncoders);
  rig.hw.has_encoders = true;
  rig.take();
  rig.command(kCmdDrive, drive_body(-100, 100));
  rig.at(100);
  rig.hw.encoder_left = 7;
  rig.hw.encoder_right = 9;
  rig.at(110);
  const Bytes s = status_of(rig);
  REQUIRE(s.size() == kStatusBlockEncodersLen);
  CHECK(static_cast<int32_t>(s[34] | (s[35] << 8) | (s[36] << 16) | (uint32_t(s[37]) << 24)) == -7);
  CHECK(static_cast<int32_t>(s[38] | (s[39] << 8) | (s[40] << 16) | (uint32_t(s[41]) << 24)) == 9);
}

TEST_CASE("begin() again (a reset) re-initialises every module") {
  Rig rig;
  rig.take();
  rig.command(kCmdConfigSet, cat({settings::kRampRate}, i16(5000)));
  rig.command(kCmdDrive, drive_body(100, 100));
  rig.command(kCmdEstop);
  rig.at(50);
  rig.fw.begin();
  CHECK_FALSE(rig.fw.safety().estop());
  CHECK(rig.fw.settings().ramp_rate() == 600);
  CHECK(rig.fw.drive().target_left() == 0);
  CHECK(rig.fw.counters().frames_ok == 0);
  CHECK(rig.hw.servo == 115);
  rig.take();
  CHECK(nak_of(rig.command(kCmdDrive, drive_body(10, 10))) == Bytes({kCmdDrive, kErrNoSession, 0}));
}
