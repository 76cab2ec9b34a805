// The virtual board behind fb_host.h: hal::Hardware with a 64-byte UART receive buffer
// and a transmit side that drains at 115200 baud, so serial_tx_room() behaves as on the
// Uno and telemetry skips frames when the line is busy.
#include "fb_host.h"

#include <deque>
#include <vector>

#include "app.h"
#include "config.h"
#include "hal.h"
#include "messages.h"

namespace {

constexpr size_t kRxBuffer = 64;                 // [bytes] HardwareSerial's receive ring
constexpr uint8_t kTxBuffer = 64;                // [bytes] HardwareSerial's transmit ring
constexpr uint32_t kBytesPerSecond = config::kBaudRate / 10;  // 8N1: 10 bits a byte

class VirtualBoard : public hal::Hardware {
 public:
  uint32_t now_ms() override { return now; }
  uint32_t now_us() override { return now * 1000u; }  // the host runs whole milliseconds
  void write_motor(uint8_t port, int16_t value) override { motor[port] = value; }
  void write_servo(uint8_t angle_deg) override { servo = angle_deg; }
  int16_t serial_read() override {
    if (rx.empty()) return -1;
    const uint8_t b = rx.front();
    rx.pop_front();
    return b;
  }
  void serial_write(const uint8_t* data, uint8_t len) override {
    // The firmware writes only what serial_tx_room() offered, as on the Uno.
    tx.insert(tx.end(), data, data + len);
    in_uart += len;
  }
  uint8_t serial_tx_room() override {
    return in_uart >= kTxBuffer ? 0 : static_cast<uint8_t>(kTxBuffer - in_uart);
  }
  bool read_encoders(uint16_t* left, uint16_t* right) override {
    *left = encoder_left;
    *right = encoder_right;
    return has_encoders;
  }

  // The UART sends kBytesPerSecond; called once per virtual millisecond.
  void drain_one_ms() {
    drain_milli += kBytesPerSecond;  // thousandths of a byte per ms
    const uint32_t bytes = drain_milli / 1000;
    drain_milli %= 1000;
    in_uart = in_uart > bytes ? in_uart - bytes : 0;
  }

  uint32_t now = 0;
  int16_t motor[config::kMotorPorts] = {0, 0, 0, 0};
  uint8_t servo = 0;
  std::deque<uint8_t> rx;
  std::vector<uint8_t> tx;
  uint32_t in_uart = 0;      // [bytes] queued in the virtual UART, not yet on the line
  uint32_t drain_milli = 0;  // [1/1000 byte] fraction carried between milliseconds
  uint32_t rx_overruns = 0;
  bool has_encoders = false;
  uint16_t encoder_left = 0;
  uint16_t encoder_right = 0;
};

}  // namespace

struct fb_host {
  explicit fb_host(uint16_t capabilities)
      : firmware(board, static_cast<uint16_t>(capabilities | protocol::kCapSimulated |
                                              protocol::kCapMotorTest),
                 0) {
    board.has_encoders = (capabilities & protocol::kCapEncoders) != 0;
    firmware.begin();
  }
  VirtualBoard board;
  app::Firmware firmware;
};

extern "C" {

fb_host* fb_host_new(uint16_t capabilities) { return new fb_host(capabilities); }

void fb_host_free(fb_host* host) { delete host; }

void fb_host_reset(fb_host* host) {
  host->board.rx.clear();
  host->firmware.begin();
}

size_t fb_host_receive(fb_host* host, const uint8_t* data, size_t len) {
  size_t accepted = 0;
  for (size_t i = 0; i < len; ++i) {
    if (host->board.rx.size() >= kRxBuffer) {
      ++host->board.rx_overruns;
      continue;
    }
    host->board.rx.push_back(data[i]);
    ++accepted;
  }
  return accepted;
}

void fb_host_run(fb_host* host, uint32_t until_ms) {
  VirtualBoard& b = host->board;
  while (static_cast<int32_t>(until_ms - b.now) > 0) {
    ++b.now;
    b.drain_one_ms();
    host->firmware.poll();
  }
}

size_t fb_host_transmitted(fb_host* host, uint8_t* out, size_t cap) {
  std::vector<uint8_t>& tx = host->board.tx;
  const size_t n = tx.size() < cap ? tx.size() : cap;
  for (size_t i = 0; i < n; ++i) out[i] = tx[i];
  tx.erase(tx.begin(), tx.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

void fb_host_outputs(const fb_host* host, int16_t* motors4, uint8_t* servo_deg) {
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) motors4[p] = host->board.motor[p];
  *servo_deg = host->board.servo;
}

void fb_host_targets(const fb_host* host, int16_t* left, int16_t* right) {
  *left = host->firmware.drive().target_left();
  *right = host->firmware.drive().target_right();
}

uint32_t fb_host_now_ms(const fb_host* host) { return host->board.now; }

uint32_t fb_host_rx_overruns(const fb_host* host) { return host->board.rx_overruns; }

void fb_host_set_encoders(fb_host* host, uint16_t left, uint16_t right) {
  host->board.encoder_left = left;
  host->board.encoder_right = right;
}

}  // extern "C"
