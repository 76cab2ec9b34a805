#include "crc16.h"

namespace protocol {

uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  // Bitwise rather than a 512-byte table: flash matters more than the ~100 cycles a byte
  // costs (a byte arrives every 1389 cycles at 115200 baud and 16 MHz).
  crc ^= static_cast<uint16_t>(byte) << 8;
  for (uint8_t bit = 0; bit < 8; ++bit) {
    crc = (crc & 0x8000) ? static_cast<uint16_t>((crc << 1) ^ 0x1021)
                         : static_cast<uint16_t>(crc << 1);
  }
  return crc;
}

uint16_t crc16(const uint8_t* data, uint8_t len) {
  uint16_t crc = kCrcInit;
  for (uint8_t i = 0; i < len; ++i) crc = crc16_update(crc, data[i]);
  return crc;
}

}  // namespace protocol
