// The real adapter: Adafruit Motor Shield v1 (AFMotor) and the Arduino Servo library.
// Thin by design: it translates hal::Hardware calls and holds no logic.
#include <AFMotor.h>
#include <Arduino.h>
#include <Servo.h>

#include "adapter.h"
#include "arduino_serial.h"
#include "config.h"
#include "encoders.h"
#include "messages.h"
#include "pins.h"

namespace {

// M1/M2 run on timer 2, here at 1 kHz (the rate most 4WD kits use; gear motors keep
// their torque at low duty). AFMotor leaves timer 0 (M3/M4, and millis()) untouched.
AF_DCMotor g_motors[config::kMotorPorts] = {
    AF_DCMotor(1, MOTOR12_1KHZ), AF_DCMotor(2, MOTOR12_1KHZ),
    AF_DCMotor(3, MOTOR34_1KHZ), AF_DCMotor(4, MOTOR34_1KHZ)};
Servo g_servo;

class ShieldHardware : public ArduinoSerialHardware {
 public:
  void write_motor(uint8_t port, int16_t value) override {
    AF_DCMotor& m = g_motors[port];
    if (value == 0) {
      m.setSpeed(0);
      m.run(RELEASE);
      return;
    }
    m.setSpeed(static_cast<uint8_t>(value > 0 ? value : -value));
    m.run(value > 0 ? FORWARD : BACKWARD);
  }

  void write_servo(uint8_t angle_deg) override { g_servo.write(angle_deg); }
};

ShieldHardware g_hardware;

}  // namespace

namespace adapter {

hal::Hardware& begin() {
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) g_hardware.write_motor(p, 0);
  Serial.begin(config::kBaudRate);
  g_servo.attach(pins::kPanServo);
  encoders::begin();
  return g_hardware;
}

uint16_t capabilities() {
  return protocol::kCapMotorTest | (encoders::enabled() ? static_cast<uint16_t>(protocol::kCapEncoders) : 0);
}

}  // namespace adapter
