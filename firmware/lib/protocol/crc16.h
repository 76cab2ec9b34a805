// CRC-16/CCITT-FALSE: polynomial 0x1021, initial 0xFFFF, no reflection, no final XOR.
// Check value: crc16("123456789") == 0x29B1.
#pragma once

#include <stdint.h>

namespace protocol {

constexpr uint16_t kCrcInit = 0xFFFF;

// Returns the CRC after adding one byte to a running CRC.
uint16_t crc16_update(uint16_t crc, uint8_t byte);

// Returns the CRC of len bytes at data.
uint16_t crc16(const uint8_t* data, uint8_t len);

}  // namespace protocol
