#include "frame.h"

#include "cobs.h"
#include "crc16.h"
#include "errors.h"
#include "messages.h"

namespace protocol {

void FrameDecoder::reset() {
  len_ = 0;
  discarding_ = false;
  error_ = kErrNone;
  packet_.seq = 0;
  packet_.type = 0;
  packet_.body_len = 0;
  packet_.body = buf_;
}

Decoded FrameDecoder::feed(uint8_t byte) {
  if (byte == 0) {
    if (discarding_) {
      discarding_ = false;  // this delimiter ends the overlong frame; already reported
      len_ = 0;
      return Decoded::kNothing;
    }
    return finish_frame();
  }
  if (discarding_) return Decoded::kNothing;
  buf_[len_++] = byte;
  if (len_ == config::kTooLongAt) {
    discarding_ = true;
    len_ = 0;
    error_ = kErrFrameTooLong;
    return Decoded::kError;
  }
  return Decoded::kNothing;
}

Decoded FrameDecoder::finish_frame() {
  const uint8_t encoded_len = len_;
  len_ = 0;
  if (encoded_len == 0) return Decoded::kNothing;  // a lone delimiter flushes, silently

  uint8_t n = 0;
  if (!cobs_decode(buf_, encoded_len, buf_, &n)) {
    error_ = kErrBadCobs;
    return Decoded::kError;
  }
  if (n < config::kPacketOverhead) {
    error_ = kErrFrameTooShort;
    return Decoded::kError;
  }
  const uint8_t payload_len = static_cast<uint8_t>(n - 2);
  if (crc16(buf_, payload_len) != get_u16(buf_ + payload_len)) {
    error_ = kErrBadCrc;
    return Decoded::kError;
  }
  packet_.seq = buf_[0];
  packet_.type = buf_[1];
  packet_.body_len = static_cast<uint8_t>(payload_len - 2);
  packet_.body = buf_ + 2;
  return Decoded::kPacket;
}

uint8_t encode_frame(uint8_t seq, uint8_t type, const uint8_t* body, uint8_t body_len,
                     uint8_t* out) {
  if (body_len > config::kMaxBody) return 0;
  uint8_t packet[config::kMaxPacket];
  packet[0] = seq;
  packet[1] = type;
  for (uint8_t i = 0; i < body_len; ++i) packet[2 + i] = body[i];
  const uint8_t payload_len = static_cast<uint8_t>(2 + body_len);
  put_u16(packet + payload_len, crc16(packet, payload_len));
  const uint8_t n = cobs_encode(packet, static_cast<uint8_t>(payload_len + 2), out);
  out[n] = 0;
  return static_cast<uint8_t>(n + 1);
}

}  // namespace protocol
