// The simulation adapter for simavr: the real firmware on a simulated ATmega328P, with the
// motor shield and servo replaced by a block of RAM that the simavr harness
// (firmware/simavr/uno_harness.c) reads by its symbol name. Serial, millis() and the
// watchdog are the real Arduino core on simavr's emulated peripherals.
#include <Arduino.h>

#include "adapter.h"
#include "arduino_serial.h"
#include "config.h"
#include "encoders.h"
#include "messages.h"

extern "C" {

// Layout shared with the harness; bump version when it changes.
struct FloorbotSimIo {
  char magic[4];           // "FBIO"
  uint8_t version;         // 2
  uint8_t servo_deg;       // [deg] last servo write
  int16_t motor[4];        // [units] last write per port M1..M4, + = FORWARD
  uint16_t motor_writes;   // count of motor writes (wraps)
  // Non-zero while a write is under way. The harness looks at this block between any two
  // instructions, and a 16-bit store is two (high byte first): it skips those moments.
  uint8_t writing;
};

volatile FloorbotSimIo floorbot_sim_io __attribute__((used)) = {
    {'F', 'B', 'I', 'O'}, 2, 0, {0, 0, 0, 0}, 0, 0};

}  // extern "C"

namespace {

class SimulatedHardware : public ArduinoSerialHardware {
 public:
  void write_motor(uint8_t port, int16_t value) override {
    floorbot_sim_io.writing = 1;
    floorbot_sim_io.motor[port] = value;
    floorbot_sim_io.motor_writes = static_cast<uint16_t>(floorbot_sim_io.motor_writes + 1);
    floorbot_sim_io.writing = 0;
  }

  void write_servo(uint8_t angle_deg) override { floorbot_sim_io.servo_deg = angle_deg; }
};

SimulatedHardware g_hardware;

}  // namespace

namespace adapter {

hal::Hardware& begin() {
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) g_hardware.write_motor(p, 0);
  Serial.begin(config::kBaudRate);
  encoders::begin();
  return g_hardware;
}

uint16_t capabilities() {
  return protocol::kCapSimulated | protocol::kCapMotorTest |
         (encoders::enabled() ? static_cast<uint16_t>(protocol::kCapEncoders) : 0);
}

}  // namespace adapter
