#include "cobs.h"

namespace protocol {

uint8_t cobs_encode(const uint8_t* in, uint8_t len, uint8_t* out) {
  uint8_t code_at = 0;  // where the code byte of the current block goes
  uint8_t code = 1;     // distance from that code byte to the next zero
  uint8_t w = 1;
  for (uint8_t r = 0; r < len; ++r) {
    if (in[r] == 0) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
    } else {
      out[w++] = in[r];
      ++code;
    }
  }
  out[code_at] = code;
  return w;
}

bool cobs_decode(const uint8_t* in, uint8_t len, uint8_t* out, uint8_t* out_len) {
  uint8_t r = 0;
  uint8_t w = 0;
  while (r < len) {
    const uint8_t code = in[r];
    if (code == 0 || code - 1 > len - r - 1) return false;
    ++r;
    for (uint8_t i = 1; i < code; ++i) {
      const uint8_t byte = in[r++];
      if (byte == 0) return false;
      out[w++] = byte;
    }
    // A block shorter than 254 data bytes stands for its data and a zero, except the last
    // block, whose zero is the frame delimiter itself.
    if (code < 0xFF && r < len) out[w++] = 0;
  }
  *out_len = w;
  return true;
}

}  // namespace protocol
