// The parts of hal::Hardware that both Uno adapters implement the same way: millis(), the
// hardware serial port and the optional encoders. The adapters add the motor shield and
// servo (real or simulated) on top.
#pragma once

#include <Arduino.h>

#include "encoders.h"
#include "hal.h"

class ArduinoSerialHardware : public hal::Hardware {
 public:
  uint32_t now_ms() override { return millis(); }

  uint32_t now_us() override { return micros(); }

  int16_t serial_read() override { return Serial.available() > 0 ? Serial.read() : -1; }

  void serial_write(const uint8_t* data, uint8_t len) override { Serial.write(data, len); }

  uint8_t serial_tx_room() override {
    const int room = Serial.availableForWrite();
    return static_cast<uint8_t>(room > 255 ? 255 : room);
  }

  bool read_encoders(uint16_t* left, uint16_t* right) override {
    return encoders::read(left, right);
  }

 protected:
  ~ArduinoSerialHardware() {}
};
