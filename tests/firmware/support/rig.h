// A firmware on a fake board, driven as a timeline: "at t=0 send X, at t=120 ms expect Y".
#pragma once

#include <cstdint>
#include <vector>

#include "app.h"
#include "fake_hardware.h"
#include "wire.h"

class Rig {
 public:
  // start_session: send the companion's HELLO first (motion is refused before it), and
  // forget what the boot and the HELLO sent.
  explicit Rig(uint16_t capabilities = protocol::kCapSimulated | protocol::kCapMotorTest,
               uint8_t reset_cause = 0, bool start_session = true)
      : fw(hw, capabilities, reset_cause) {
    fw.begin();
    if (start_session) {
      send(frame(kHelloSeq, protocol::kCmdHello, {config::kProtocolVersion}));
      hw.tx.clear();
    }
  }

  static constexpr uint8_t kHelloSeq = 200;  // out of the way of the tests' 1, 2, ...

  // Advances the fake clock to t_ms and runs one main-loop pass.
  void at(uint32_t t_ms) {
    hw.now = t_ms;
    hw.now_us_extra = 0;
    fw.poll();
  }

  // Sets the fake clock to t_us (millis() exact: t_us / 1000) and runs one pass.
  void at_us(uint32_t t_us) {
    hw.now = t_us / 1000;
    hw.now_us_extra = t_us % 1000;
    fw.poll();
  }

  // Runs one pass every ms from the current time up to t_ms (time as on the real loop).
  void run_until(uint32_t t_ms) {
    while (hw.now < t_ms) at(hw.now + 1);
  }

  // Queues bytes on the UART and runs one pass at the current time.
  void send(const Bytes& bytes) {
    hw.receive(bytes);
    fw.poll();
  }

  // Sends a command with the next sequence number; returns the replies it produced.
  std::vector<Sent> command(uint8_t type, const Bytes& body = {}) {
    last_seq = static_cast<uint8_t>(last_seq == 255 ? 1 : last_seq + 1);
    send(frame(last_seq, type, body));
    return take();
  }

  // Sends a command and tells whether exactly one plain ACK of it came back.
  bool command_acked(uint8_t type, const Bytes& body = {});

  // Everything the firmware sent since the last take(), decoded.
  std::vector<Sent> take() {
    std::vector<Sent> out = decode_all(hw.tx);
    hw.tx.clear();
    return out;
  }

  FakeHardware hw;
  app::Firmware fw;
  uint8_t last_seq = 0;
};

// True when replies hold exactly one ACK of type for the last command.
inline bool acked(const std::vector<Sent>& replies, uint8_t type, uint8_t seq) {
  return replies.size() == 1 && replies[0].type == protocol::kRepAck && replies[0].seq == seq &&
         replies[0].body.size() == 2 && replies[0].body[0] == type && replies[0].body[1] == 0;
}

inline bool Rig::command_acked(uint8_t type, const Bytes& body) {
  const std::vector<Sent> replies = command(type, body);
  return acked(replies, type, last_seq);
}

// The NAK in replies as {rejected_type, error, detail}, or an empty vector.
inline Bytes nak_of(const std::vector<Sent>& replies) {
  for (const Sent& s : replies) {
    if (s.type == protocol::kRepNak) return s.body;
  }
  return {};
}
