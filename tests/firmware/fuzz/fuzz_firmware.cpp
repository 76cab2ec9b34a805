// libFuzzer target: arbitrary bytes on the UART, split into passes at arbitrary times.
// Checked on every input (with AddressSanitizer and UBSan):
//  - the frame decoder only yields packets within the length bound, whose re-encoding is
//    byte-for-byte the frame that carried them;
//  - the firmware never drives a port outside -255..255 and never moves a motor unless the
//    frames so far allow it (support/motion_oracle.h, judged frame by frame: a refused
//    DRIVE allows nothing, a STOP ends what an accepted one allowed);
//  - it never writes more than the transmit buffer has room for (the UART's room is used
//    up by writes and freed at line rate, or not at all while the line is stalled);
//  - every frame the firmware sends decodes cleanly.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "../support/fake_hardware.h"
#include "../support/motion_oracle.h"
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
  hw.tx_fills = true;
  hw.tx_room = FakeHardware::kTxCapacity;
  app::Firmware fw(hw, protocol::kCapSimulated | protocol::kCapMotorTest, 0);
  fw.begin();
  MotionOracle oracle;
  // First byte of each 16-byte chunk: how far the clock moves before that pass [ms] (bits
  // 0-5), and whether the line stalls meanwhile (bit 6; else it sends 11.52 bytes a ms).
  for (size_t at = 0; at < size; at += 16) {
    const uint32_t ms = data[at] % 64;
    hw.now += ms;
    if (!(data[at] & 0x40)) hw.transmit(ms * 12);
    const size_t end = at + 16 < size ? at + 16 : size;
    for (size_t i = at + 1; i < end; ++i) {
      hw.rx.push_back(data[i]);
      oracle.feed(data[i]);
    }
    fw.poll();
    for (int p = 0; p < 4; ++p) {
      check(hw.motor[p] >= -255 && hw.motor[p] <= 255);
      check(oracle.could_move() || hw.motor[p] == 0);
    }
    check(hw.blocking_writes == 0);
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
