// Error codes sent in NAK frames (docs/protocol.md §5). The firmware sends only the code;
// the companion owns the human text (companion/floorbot/link/errors.py).
#pragma once

#include <stdint.h>

namespace protocol {

enum Error : uint8_t {
  kErrNone = 0,
  kErrBadCrc = 1,          // CRC-16 mismatch
  kErrFrameTooLong = 2,    // kTooLongAt bytes without a delimiter
  kErrFrameTooShort = 3,   // decoded packet shorter than seq + type + crc
  kErrBadCobs = 4,         // a COBS code byte points past the end of the frame
  kErrUnknownType = 5,     // type is not a command
  kErrBadLength = 6,       // body length wrong for the type; detail = expected length
  kErrOutOfRange = 7,      // a field outside its range; detail = field index
  kErrEstopActive = 8,     // DRIVE or MOTOR_TEST while the e-stop is latched
  kErrBadKey = 9,          // unknown configuration key; detail = the key
  kErrNoSession = 10,      // DRIVE or MOTOR_TEST before the first HELLO since boot
};

// True for the errors of section 1: the frame's seq and type cannot be trusted.
inline bool is_frame_error(uint8_t error) {
  return error >= kErrBadCrc && error <= kErrBadCobs;
}

}  // namespace protocol
