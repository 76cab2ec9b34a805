// Optional wheel encoders (build flag FLOORBOT_ENCODERS=1): rising edges on pins::
// kEncoderLeft/kEncoderRight counted by a pin-change interrupt. Shared by both adapters.
#pragma once

#include <stdint.h>

namespace encoders {

// True when the build counts encoder edges.
bool enabled();

// Configures the pins and the interrupt (no-op without FLOORBOT_ENCODERS).
void begin();

// Raw edge counts (wrapping); returns enabled().
bool read(uint16_t* left, uint16_t* right);

}  // namespace encoders
