// The fuzz target's motion oracle (support/motion_oracle.h): it must judge each frame, so
// that after a refused or stopped motion command a bad frame that moved a motor is caught.
#include "../support/doctest_main.h"

#include "../support/motion_oracle.h"
#include "../support/wire.h"
#include "config.h"

using namespace protocol;

namespace {

Bytes drive_body(int16_t left, int16_t right) { return cat(i16(left), i16(right)); }

void feed(MotionOracle& oracle, const Bytes& bytes) {
  for (uint8_t b : bytes) oracle.feed(b);
}

MotionOracle in_session() {
  MotionOracle oracle;
  feed(oracle, frame(1, kCmdHello, {config::kProtocolVersion}));
  return oracle;
}

}  // namespace

TEST_CASE("nothing may move at boot, nor after a DRIVE refused for want of a HELLO") {
  MotionOracle oracle;
  CHECK_FALSE(oracle.could_move());
  feed(oracle, frame(1, kCmdDrive, drive_body(100, 100)));
  CHECK_FALSE(oracle.could_move());
  feed(oracle, frame(2, kCmdHello, {1}));
  feed(oracle, frame(3, kCmdDrive, drive_body(100, 100)));
  CHECK(oracle.could_move());
}

TEST_CASE("a DRIVE or MOTOR_TEST the firmware refuses allows nothing") {
  MotionOracle oracle = in_session();
  feed(oracle, frame(2, kCmdDrive, drive_body(256, 0)));       // out of range
  feed(oracle, frame(3, kCmdDrive, {1, 0, 1}));                // wrong length
  feed(oracle, frame(4, kCmdMotorTest, cat({4}, i16(100))));   // no port 4
  feed(oracle, frame(5, kCmdMotorTest, cat({0}, i16(-300))));  // out of range
  CHECK_FALSE(oracle.could_move());
  feed(oracle, frame(6, kCmdEstop));
  feed(oracle, frame(7, kCmdDrive, drive_body(50, 50)));  // e-stop latched
  CHECK_FALSE(oracle.could_move());
  feed(oracle, frame(8, kCmdEstopClear));
  CHECK_FALSE(oracle.could_move());  // clearing restarts nothing
  feed(oracle, frame(9, kCmdMotorTest, cat({3}, i16(-255))));
  CHECK(oracle.could_move());
}

TEST_CASE("STOP and ESTOP end what an accepted command allowed; a refused one changes nothing") {
  MotionOracle oracle = in_session();
  feed(oracle, frame(2, kCmdDrive, drive_body(100, 100)));
  feed(oracle, frame(3, kCmdDrive, drive_body(300, 100)));  // refused: the first still ramps
  CHECK(oracle.could_move());
  feed(oracle, frame(4, kCmdStop));
  CHECK_FALSE(oracle.could_move());
  feed(oracle, frame(5, kCmdDrive, drive_body(0, 0)));  // accepted (it would ramp down)
  CHECK(oracle.could_move());
  feed(oracle, frame(6, kCmdEstop));
  CHECK_FALSE(oracle.could_move());
}

TEST_CASE("a corrupted motion frame allows nothing") {
  MotionOracle oracle = in_session();
  Bytes bad = frame(2, kCmdDrive, drive_body(100, 100));
  bad[3] ^= 0x20;
  feed(oracle, bad);
  CHECK_FALSE(oracle.could_move());
}
