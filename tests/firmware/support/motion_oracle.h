// The fuzz target's independent judge of when a motor may turn: it decodes the same bytes
// as the firmware and says, after each frame, whether the frames so far allow any output
// to be non-zero. It is permissive where the firmware may stop on its own (the link
// watchdog) and strict where the protocol says nothing moves.
#pragma once

#include <cstdint>

#include "config.h"
#include "frame.h"
#include "messages.h"

class MotionOracle {
 public:
  // Feeds one byte the firmware also receives.
  void feed(uint8_t byte) {
    if (decoder_.feed(byte) == protocol::Decoded::kPacket) on_packet(decoder_.packet());
  }

  // True when an output may be non-zero now.
  bool could_move() const { return could_move_; }

 private:
  // The protocol's rules (docs/protocol.md §3, §6), restated from the document rather than
  // taken from the firmware: a motion command is accepted when its body has the right
  // length and fields, a HELLO has started a session, and no e-stop is latched; it then
  // allows motion (a DRIVE(0, 0) too: outputs ramp down). STOP and ESTOP end it. A refused
  // command changes nothing.
  void on_packet(const protocol::Packet& p) {
    using namespace protocol;
    const bool accepted_state = session_ && !estop_;
    switch (p.type) {
      case kCmdHello:
        if (p.body_len == 1) session_ = true;
        break;
      case kCmdStop:
      case kCmdEstop:
        if (p.body_len != 0) break;
        could_move_ = false;
        if (p.type == kCmdEstop) estop_ = true;
        break;
      case kCmdEstopClear:
        if (p.body_len == 0) estop_ = false;
        break;
      case kCmdDrive:
        if (p.body_len == 4 && in_range(get_i16(p.body)) && in_range(get_i16(p.body + 2)) &&
            accepted_state) {
          could_move_ = true;
        }
        break;
      case kCmdMotorTest:
        if (p.body_len == 3 && p.body[0] < config::kMotorPorts && in_range(get_i16(p.body + 1)) &&
            accepted_state) {
          could_move_ = true;
        }
        break;
      default:
        break;
    }
  }

  static bool in_range(int16_t value) {
    return value >= -config::kOutputLimit && value <= config::kOutputLimit;
  }

  protocol::FrameDecoder decoder_;
  bool session_ = false;
  bool estop_ = false;
  bool could_move_ = false;
};
