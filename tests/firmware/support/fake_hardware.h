// A fake of hal::Hardware for timeline tests: time moves only when the test says so,
// received bytes are queued by the test, and everything the firmware does is recorded.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "hal.h"

struct MotorWrite {
  uint32_t at_ms;
  uint8_t port;
  int16_t value;
};

class FakeHardware : public hal::Hardware {
 public:
  uint32_t now_ms() override { return now; }
  uint32_t now_us() override {
    now_us_extra += now_us_step;  // a pass takes time on a real board
    return now * 1000u + now_us_extra - now_us_step;
  }
  void write_motor(uint8_t port, int16_t value) override {
    motor[port] = value;
    motor_writes.push_back({now, port, value});
  }
  void write_servo(uint8_t angle_deg) override {
    servo = angle_deg;
    servo_writes.push_back(angle_deg);
  }
  int16_t serial_read() override {
    if (rx.empty()) return -1;
    const uint8_t b = rx.front();
    rx.pop_front();
    return b;
  }
  void serial_write(const uint8_t* data, uint8_t len) override {
    if (len > tx_room) ++blocking_writes;  // the Uno would wait here for the line
    tx.insert(tx.end(), data, data + len);
    if (tx_fills) tx_room = static_cast<uint8_t>(len > tx_room ? 0 : tx_room - len);
  }
  uint8_t serial_tx_room() override { return tx_room; }
  bool read_encoders(uint16_t* left, uint16_t* right) override {
    *left = encoder_left;
    *right = encoder_right;
    return has_encoders;
  }

  void receive(const std::vector<uint8_t>& bytes) { rx.insert(rx.end(), bytes.begin(), bytes.end()); }

  // With tx_fills: the line has sent n more bytes, whose room is free again.
  void transmit(unsigned n) {
    const unsigned room = tx_room + n;
    tx_room = static_cast<uint8_t>(room > kTxCapacity ? kTxCapacity : room);
  }

  // HardwareSerial's transmit ring holds 64 bytes, of which availableForWrite() offers 63.
  static constexpr uint8_t kTxCapacity = 63;

  uint32_t now = 0;                 // [ms] set by the test: millis()
  uint32_t now_us_extra = 0;        // [us] how far micros() is past now * 1000 (the Uno's
                                    // millis() lags micros() by up to 2 ms)
  uint32_t now_us_step = 0;         // [us] micros() advances this much at every call
  int16_t motor[4] = {0, 0, 0, 0};  // last value written per port
  std::vector<MotorWrite> motor_writes;
  int servo = -1;                   // last angle written, -1 before any
  std::vector<uint8_t> servo_writes;
  std::deque<uint8_t> rx;           // bytes the firmware has yet to read
  std::vector<uint8_t> tx;          // bytes the firmware sent
  uint8_t tx_room = 64;             // what serial_tx_room() reports
  bool tx_fills = false;            // writes use up tx_room (then the test transmit()s)
  int blocking_writes = 0;          // serial_write() calls longer than tx_room
  bool has_encoders = false;
  uint16_t encoder_left = 0;
  uint16_t encoder_right = 0;
};
