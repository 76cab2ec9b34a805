// The Uno adapter the firmware runs on: exactly one of adapter_afmotor.cpp (the real motor
// shield and servo) or adapter_sim.cpp (simulated outputs for simavr) is built.
#pragma once

#include <stdint.h>

#include "hal.h"

namespace adapter {

// Brings up the board (serial port, motor outputs released, servo attached) and returns
// the hardware seam for the firmware.
hal::Hardware& begin();

// The protocol::Capability bits this adapter provides.
uint16_t capabilities();

}  // namespace adapter
