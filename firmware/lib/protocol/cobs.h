// COBS, Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999), for packets shorter
// than one 254-byte block: the encoding holds no 0x00, so 0x00 can delimit frames.
#pragma once

#include <stdint.h>

namespace protocol {

// Encodes len bytes of in into out (len + 1 bytes, no delimiter); returns the length
// written. len must be below 254. in and out must not overlap.
uint8_t cobs_encode(const uint8_t* in, uint8_t len, uint8_t* out);

// Decodes len encoded bytes (no delimiter) into out, which may be the same buffer as in
// (decoding never writes ahead of what it reads). Returns false on malformed input (a
// zero byte, or a code byte pointing past the end); *out_len is the decoded length.
bool cobs_decode(const uint8_t* in, uint8_t len, uint8_t* out, uint8_t* out_len);

}  // namespace protocol
