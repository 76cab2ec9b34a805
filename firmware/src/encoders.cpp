#include "encoders.h"

#include <Arduino.h>
#include <util/atomic.h>

#include "pins.h"

#ifndef FLOORBOT_ENCODERS
#define FLOORBOT_ENCODERS 0
#endif

namespace encoders {

#if FLOORBOT_ENCODERS

namespace {
// Written by the ISR only; read with interrupts off.
volatile uint16_t g_left = 0;
volatile uint16_t g_right = 0;
volatile uint8_t g_last_pins = 0;
}  // namespace

// A0 = PC0 = PCINT8, A1 = PC1 = PCINT9.
static_assert(pins::kEncoderLeft == A0 && pins::kEncoderRight == A1,
              "the ISR reads PORTC bits 0 and 1");

ISR(PCINT1_vect) {
  const uint8_t now = PINC;
  const uint8_t rising = static_cast<uint8_t>(now & ~g_last_pins);
  g_last_pins = now;
  if (rising & _BV(PC0)) g_left = static_cast<uint16_t>(g_left + 1);
  if (rising & _BV(PC1)) g_right = static_cast<uint16_t>(g_right + 1);
}

bool enabled() { return true; }

void begin() {
  pinMode(pins::kEncoderLeft, INPUT_PULLUP);
  pinMode(pins::kEncoderRight, INPUT_PULLUP);
  g_last_pins = PINC;
  PCMSK1 |= _BV(PCINT8) | _BV(PCINT9);
  PCICR |= _BV(PCIE1);
}

bool read(uint16_t* left, uint16_t* right) {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    *left = g_left;
    *right = g_right;
  }
  return true;
}

#else

bool enabled() { return false; }
void begin() {}
bool read(uint16_t* left, uint16_t* right) {
  *left = 0;
  *right = 0;
  return false;
}

#endif

}  // namespace encoders
