// libFuzzer target: arbitrary bytes on the UART, split into passes at arbitrary times.
// Checked on every input (with AddressSanitizer and UBSan):
//  - the frame decoder only yields packets within the length bound, whose re-encoding is
//    byte-for-byte the frame that carried them;
//  - the firmware never drives a port outside -255..255 and never moves a motor unless
//    it decoded a valid DRIVE or MOTOR_TEST frame;
//  - every frame the firmware sends decodes cleanly.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "../support/fake_hardware.h"
#include "../support/wire.h"
#include "app.h"
#include "frame.h"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void fuzz_decoder(const uint8_t* data, size_t size) {
  protocol::FrameDecoder d;
  Bytes since_delimiter;
  for (size_t i = 0; i < size; ++i) {
    since_delimiter.push_back(data[i]);
    const protocol::Decoded r = d.feed(data[i]);
    if (data[i] == 0) {
      if (r == protocol::Decoded::kPacket) {
        const protocol::Packet& p = d.packet();
        check(p.body_len <= config::kMaxBody);
        check(frame(p.seq, p.type, Bytes(p.body, p.body + p.body_len)) == since_delimiter);
      }
      since_delimiter.clear();
    } else {
      check(r != protocol::Decoded::kPacket);  // packets complete only on a delimiter
    }
  }
}

void fuzz_firmware(const uint8_t* data, size_t size) {
  FakeHardware hw;
  app::Firmware fw(hw, protocol::kCapSimulated | protocol::kCapMotorTest, 0);
  fw.begin();
  // Passes a valid DRIVE or MOTOR_TEST would have to reach the firmware through.
  protocol::FrameDecoder shadow;
  bool could_move = false;
  // First byte of each 16-byte chunk: how far the clock moves before that pass [ms].
  for (size_t at = 0; at < size; at += 16) {
    hw.now += data[at] % 64;
    const size_t end = at + 16 < size ? at + 16 : size;
    for (size_t i = at + 1; i < end; ++i) {
      hw.rx.push_back(data[i]);
      if (shadow.feed(data[i]) == protocol::Decoded::kPacket) {
        const uint8_t type = shadow.packet().type;
        could_move |= type == protocol::kCmdDrive || type == protocol::kCmdMotorTest;
      }
    }
    hw.tx_room = static_cast<uint8_t>(data[at] & 0x40 ? 8 : 64);
    fw.poll();
    for (int p = 0; p < 4; ++p) {
      check(hw.motor[p] >= -255 && hw.motor[p] <= 255);
      check(could_move || hw.motor[p] == 0);
    }
  }
  int errors = 0;
  decode_all(hw.tx, &errors);
  check(errors == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz_decoder(data, size);
  fuzz_firmware(data, size);
  return 0;
}
