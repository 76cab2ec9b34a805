// Frames on the wire: COBS(seq, type, body, crc16) followed by 0x00 (docs/protocol.md §1-2).
#pragma once

#include <stdint.h>

#include "config.h"

namespace protocol {

// A decoded, CRC-checked packet. body points into the decoder's buffer and stays valid
// until the next call to FrameDecoder::feed().
struct Packet {
  uint8_t seq;
  uint8_t type;
  uint8_t body_len;    // [bytes] 0..config::kMaxBody
  const uint8_t* body;
};

// What one received byte completed.
enum class Decoded : uint8_t {
  kNothing,  // the byte was accumulated (or ignored)
  kPacket,   // a valid packet is ready: FrameDecoder::packet()
  kError,    // a frame was rejected: FrameDecoder::error() (a frame-level Error)
};

// Streaming frame decoder. Resynchronises on every 0x00: garbage or a truncated frame
// costs at most the frame in progress.
class FrameDecoder {
 public:
  FrameDecoder() { reset(); }

  // Forgets any partial frame.
  void reset();

  // Feeds one received byte.
  Decoded feed(uint8_t byte);

  // The packet completed by the last feed() that returned kPacket.
  const Packet& packet() const { return packet_; }

  // The error of the last feed() that returned kError.
  uint8_t error() const { return error_; }

 private:
  Decoded finish_frame();

  uint8_t buf_[config::kTooLongAt];
  uint8_t len_;        // [bytes] accumulated since the last delimiter
  bool discarding_;    // an overlong frame is being skipped up to the next 0x00
  uint8_t error_;
  Packet packet_;
};

// Encodes a packet as a complete wire frame (delimiter included) into out, which must
// hold config::kMaxFrame bytes. Returns the frame length, or 0 if body_len is too long.
uint8_t encode_frame(uint8_t seq, uint8_t type, const uint8_t* body, uint8_t body_len,
                     uint8_t* out);

}  // namespace protocol
