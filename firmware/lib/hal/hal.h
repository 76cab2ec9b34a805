// The narrow seam between the portable firmware and the hardware: a clock, four motor
// ports, one servo and the serial port. The Uno adapters (firmware/src/) implement it
// with AFMotor and Servo, or with simulated outputs; tests implement it with a fake.
#pragma once

#include <stdint.h>

namespace hal {

class Hardware {
 public:
  // [ms] since boot, monotonic, wrapping after 49.7 days. On the Uno this is millis(),
  // which may lag now_us() by up to 2 ms (it counts 1.024-ms timer overflows and makes up
  // the difference by skipping a value now and then).
  virtual uint32_t now_ms() = 0;

  // [us] since boot, monotonic, wrapping after 71.6 minutes: for intervals shorter than
  // that (the link watchdog, the STOP guard). micros() on the Uno, 4 us resolution.
  virtual uint32_t now_us() = 0;

  // Drives motor port 0..3 (AFMotor M1..M4) at value -255..255; + = FORWARD, 0 = RELEASE.
  virtual void write_motor(uint8_t port, int16_t value) = 0;

  // Moves the pan servo to angle_deg [deg], 0..180.
  virtual void write_servo(uint8_t angle_deg) = 0;

  // The next received byte 0..255, or -1 when none is waiting.
  virtual int16_t serial_read() = 0;

  // Queues len bytes for transmission. The firmware writes only what serial_tx_room() said
  // fits; more would make the Uno's implementation wait for the line.
  virtual void serial_write(const uint8_t* data, uint8_t len) = 0;

  // [bytes] that serial_write() would queue now without waiting.
  virtual uint8_t serial_tx_room() = 0;

  // Raw encoder edge counts of the left and right wheel (unsigned, wrapping); returns
  // false when the build has no encoders.
  virtual bool read_encoders(uint16_t* left, uint16_t* right) = 0;

 protected:
  ~Hardware() {}  // not deleted through this interface (no heap on the Uno)
};

}  // namespace hal
