// Test helpers to build command frames and read back what the firmware sent.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "frame.h"
#include "messages.h"

using Bytes = std::vector<uint8_t>;

// A complete wire frame for (seq, type, body).
inline Bytes frame(uint8_t seq, uint8_t type, const Bytes& body = {}) {
  uint8_t out[config::kMaxFrame];
  const uint8_t n = protocol::encode_frame(seq, type, body.data(),
                                           static_cast<uint8_t>(body.size()), out);
  return Bytes(out, out + n);
}

inline Bytes i16(int16_t v) {
  return {static_cast<uint8_t>(v & 0xFF), static_cast<uint8_t>((v >> 8) & 0xFF)};
}

inline Bytes cat(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// One packet the firmware sent, decoded.
struct Sent {
  uint8_t seq;
  uint8_t type;
  Bytes body;
};

// Decodes every complete frame in bytes; frame-level errors are counted in *errors.
inline std::vector<Sent> decode_all(const Bytes& bytes, int* errors = nullptr) {
  protocol::FrameDecoder d;
  std::vector<Sent> out;
  for (uint8_t b : bytes) {
    const protocol::Decoded r = d.feed(b);
    if (r == protocol::Decoded::kPacket) {
      const protocol::Packet& p = d.packet();
      out.push_back({p.seq, p.type, Bytes(p.body, p.body + p.body_len)});
    } else if (r == protocol::Decoded::kError && errors) {
      ++*errors;
    }
  }
  return out;
}

inline Bytes from_hex(const std::string& hex) {
  Bytes out;
  if (hex == "-") return out;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}
