// Protocol codec: CRC-16, COBS, frames, the streaming decoder, and the shared test
// vectors that the companion's Python tests read too (tests/vectors/protocol_v1.txt).
#include "../support/doctest_main.h"

#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "../support/wire.h"
#include "cobs.h"
#include "crc16.h"
#include "errors.h"
#include "frame.h"

using protocol::Decoded;
using protocol::FrameDecoder;

namespace {

// The vectors file, found from this source file's path (tests/firmware/test_protocol/).
std::string vectors_path() {
  std::string here = __FILE__;
  const size_t cut = here.rfind("/tests/firmware/");
  const std::string root = cut == std::string::npos ? std::string(".") : here.substr(0, cut);
  return root + "/tests/vectors/protocol_v1.txt";
}

std::vector<std::vector<std::string>> read_vectors() {
  std::ifstream in(vectors_path());
  std::vector<std::vector<std::string>> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> f;
    std::string word;
    while (fields >> word) f.push_back(word);
    if (!f.empty()) lines.push_back(f);
  }
  return lines;
}

const std::map<std::string, uint8_t>& error_names() {
  static const std::map<std::string, uint8_t> names = {
      {"BAD_CRC", protocol::kErrBadCrc},
      {"FRAME_TOO_LONG", protocol::kErrFrameTooLong},
      {"FRAME_TOO_SHORT", protocol::kErrFrameTooShort},
      {"BAD_COBS", protocol::kErrBadCobs},
  };
  return names;
}

// What a fresh decoder makes of bytes: "frame:<seq>:<type>:<body hex>" or "error:<code>".
std::vector<std::string> decode_events(const Bytes& bytes) {
  FrameDecoder d;
  std::vector<std::string> out;
  for (uint8_t b : bytes) {
    const Decoded r = d.feed(b);
    if (r == Decoded::kPacket) {
      const protocol::Packet& p = d.packet();
      std::ostringstream s;
      s << "frame:" << int(p.seq) << ":" << int(p.type) << ":";
      for (uint8_t i = 0; i < p.body_len; ++i) {
        static const char* hex = "0123456789abcdef";
        s << hex[p.body[i] >> 4] << hex[p.body[i] & 15];
      }
      out.push_back(s.str());
    } else if (r == Decoded::kError) {
      out.push_back("error:" + std::to_string(d.error()));
    }
  }
  return out;
}

std::string frame_event(const std::string& seq, const std::string& type, const std::string& body) {
  return "frame:" + seq + ":" + std::to_string(std::stoi(type, nullptr, 16)) + ":" +
         (body == "-" ? std::string() : body);
}

}  // namespace

TEST_CASE("crc16 check value of CRC-16/CCITT-FALSE") {
  const uint8_t text[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(protocol::crc16(text, sizeof text) == 0x29B1);
  CHECK(protocol::crc16(text, 0) == 0xFFFF);
}

TEST_CASE("cobs round trips packets with zeros anywhere") {
  const Bytes cases[] = {{}, {0}, {0, 0}, {1}, {1, 0, 2}, {0, 1, 2, 0}, {5, 6, 7}};
  for (const Bytes& in : cases) {
    uint8_t enc[64];
    const uint8_t n = protocol::cobs_encode(in.data(), static_cast<uint8_t>(in.size()), enc);
    CHECK(n == in.size() + 1);
    for (uint8_t i = 0; i < n; ++i) CHECK(enc[i] != 0);
    uint8_t dec[64];
    uint8_t m = 0;
    REQUIRE(protocol::cobs_decode(enc, n, dec, &m));
    CHECK(Bytes(dec, dec + m) == in);
  }
}

TEST_CASE("cobs known encodings (Cheshire & Baker examples)") {
  uint8_t enc[8];
  const uint8_t zero[] = {0};
  CHECK(protocol::cobs_encode(zero, 1, enc) == 2);
  CHECK(Bytes(enc, enc + 2) == Bytes({1, 1}));
  const uint8_t mixed[] = {0x11, 0x22, 0x00, 0x33};
  CHECK(protocol::cobs_encode(mixed, 4, enc) == 5);
  CHECK(Bytes(enc, enc + 5) == Bytes({3, 0x11, 0x22, 2, 0x33}));
}

TEST_CASE("cobs rejects a code byte past the end and embedded zeros") {
  uint8_t out[8];
  uint8_t n = 0;
  const uint8_t past_end[] = {5, 1, 2};
  CHECK_FALSE(protocol::cobs_decode(past_end, 3, out, &n));
  const uint8_t zero_code[] = {0, 1};
  CHECK_FALSE(protocol::cobs_decode(zero_code, 2, out, &n));
  const uint8_t zero_data[] = {3, 1, 0};
  CHECK_FALSE(protocol::cobs_decode(zero_data, 3, out, &n));
}

TEST_CASE("a frame decodes back to its seq, type and body") {
  const Bytes body = {0x01, 0x00, 0xFF, 0x7F};
  const Bytes wire = frame(42, protocol::kCmdDrive, body);
  CHECK(wire.back() == 0);
  const std::vector<Sent> got = decode_all(wire);
  REQUIRE(got.size() == 1);
  CHECK(got[0].seq == 42);
  CHECK(got[0].type == protocol::kCmdDrive);
  CHECK(got[0].body == body);
}

TEST_CASE("encode_frame refuses a body longer than the bound") {
  uint8_t out[config::kMaxFrame];
  const uint8_t body[config::kMaxBody + 1] = {};
  CHECK(protocol::encode_frame(1, 2, body, config::kMaxBody, out) == config::kMaxFrame);
  CHECK(protocol::encode_frame(1, 2, body, config::kMaxBody + 1, out) == 0);
}

TEST_CASE("decoder: a flipped bit anywhere is rejected, never a packet") {
  const Bytes good = frame(7, protocol::kCmdDrive, {0x10, 0x00, 0x20, 0x00});
  for (size_t i = 0; i + 1 < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes bad = good;
      bad[i] ^= static_cast<uint8_t>(1 << bit);
      int errors = 0;
      const std::vector<Sent> got = decode_all(bad, &errors);
      // A flip may create a 0x00 and split the frame; still no packet may come out.
      CHECK(got.empty());
      CHECK(errors >= 1);
    }
  }
}

TEST_CASE("decoder: garbage, then a frame: resynchronised") {
  const Bytes good = frame(3, protocol::kCmdPing);
  const Bytes garbage = {0x13, 0x37, 0xFF, 0x00, 0x01, 0x00, 0xAA};
  int errors = 0;
  const std::vector<Sent> got = decode_all(cat(cat(garbage, {0}), good), &errors);
  REQUIRE(got.size() == 1);
  CHECK(got[0].seq == 3);
  CHECK(errors == 3);  // "13 37 ff", "01" (too short), "aa" before the flush
}

TEST_CASE("decoder: an overlong run is one FRAME_TOO_LONG, then a fresh frame") {
  FrameDecoder d;
  int errors = 0;
  for (int i = 0; i < 200; ++i) {
    if (d.feed(0x55) == Decoded::kError) {
      ++errors;
      CHECK(d.error() == protocol::kErrFrameTooLong);
    }
  }
  CHECK(errors == 1);
  CHECK(d.feed(0) == Decoded::kNothing);  // ends the discarded frame, silently
  Decoded last = Decoded::kNothing;
  for (uint8_t b : frame(9, protocol::kCmdStop)) last = d.feed(b);
  CHECK(last == Decoded::kPacket);
  CHECK(d.packet().seq == 9);
}

TEST_CASE("decoder: the largest frame fits, one more byte does not") {
  const Bytes body(config::kMaxBody, 0x11);
  const Bytes wire = frame(1, protocol::kRepTelemetry, body);
  CHECK(wire.size() == config::kMaxFrame);
  CHECK(decode_all(wire).size() == 1);
  Bytes longer(wire.begin(), wire.end() - 1);
  longer.push_back(0x22);
  longer.push_back(0);
  int errors = 0;
  CHECK(decode_all(longer, &errors).empty());
  CHECK(errors == 1);
}

TEST_CASE("shared vectors: tests/vectors/protocol_v1.txt") {
  const std::vector<std::vector<std::string>> lines = read_vectors();
  INFO("vectors file: " << vectors_path());
  REQUIRE(lines.size() > 20);
  std::map<std::string, std::string> frames;  // name -> expected decode event
  int checked = 0;
  for (const std::vector<std::string>& f : lines) {
    const std::string& kind = f[0];
    INFO("vector line: " << kind << " " << (f.size() > 1 ? f[1] : ""));
    if (kind == "crc") {
      REQUIRE(f.size() == 3);
      const Bytes text(f[1].begin(), f[1].end());
      CHECK(protocol::crc16(text.data(), static_cast<uint8_t>(text.size())) ==
            std::stoi(f[2], nullptr, 16));
    } else if (kind == "cobs") {
      REQUIRE(f.size() == 3);
      const Bytes packet = from_hex(f[1]);
      const Bytes encoded = from_hex(f[2]);
      uint8_t enc[64];
      const uint8_t n = protocol::cobs_encode(packet.data(), static_cast<uint8_t>(packet.size()), enc);
      CHECK(Bytes(enc, enc + n) == encoded);
      uint8_t dec[64];
      uint8_t m = 0;
      REQUIRE(protocol::cobs_decode(encoded.data(), static_cast<uint8_t>(encoded.size()), dec, &m));
      CHECK(Bytes(dec, dec + m) == packet);
    } else if (kind == "frame") {
      REQUIRE(f.size() == 6);
      const Bytes body = from_hex(f[4]);
      const Bytes wire = from_hex(f[5]);
      const uint8_t seq = static_cast<uint8_t>(std::stoi(f[2]));
      const uint8_t type = static_cast<uint8_t>(std::stoi(f[3], nullptr, 16));
      CHECK(frame(seq, type, body) == wire);
      const std::string expect = frame_event(f[2], f[3], f[4]);
      CHECK(decode_events(wire) == std::vector<std::string>{expect});
      frames[f[1]] = expect;
    } else if (kind == "reject") {
      REQUIRE(f.size() == 4);
      REQUIRE(error_names().count(f[2]) == 1);
      const std::vector<std::string> expect = {"error:" + std::to_string(error_names().at(f[2]))};
      CHECK(decode_events(from_hex(f[3])) == expect);
    } else if (kind == "stream") {
      REQUIRE(f.size() == 4);
      std::vector<std::string> expect;
      std::istringstream items(f[3] == "-" ? std::string() : f[3]);
      std::string item;
      while (std::getline(items, item, ',')) {
        if (item.empty()) continue;
        if (error_names().count(item)) {
          expect.push_back("error:" + std::to_string(error_names().at(item)));
        } else {
          REQUIRE(frames.count(item) == 1);
          expect.push_back(frames.at(item));
        }
      }
      CHECK(decode_events(from_hex(f[2])) == expect);
    } else {
      FAIL("unknown vector kind " << kind);
    }
    ++checked;
  }
  CHECK(checked == static_cast<int>(lines.size()));
}
