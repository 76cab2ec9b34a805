// The Uno pin map of floorbot (Adafruit Motor Shield v1 + pan servo).
// The shield itself uses pins 3, 5, 6, 11 (PWM of M2, M4, M3, M1) and 4, 7, 8, 12 (its
// 74HC595 shift register); those are not free for anything else.
#pragma once

#include <stdint.h>

namespace pins {

constexpr uint8_t kPanServo = 10;  // shield header "SERVO 1"; seed 002 attaches pin 10

// Optional wheel encoders (build flag FLOORBOT_ENCODERS): pins 2 and 3 are the Uno's
// external interrupts, but pin 3 is M2's PWM on this shield, so both encoders use
// pin-change interrupts on the free analog pins.
constexpr uint8_t kEncoderLeft = 14;   // A0, PCINT8
constexpr uint8_t kEncoderRight = 15;  // A1, PCINT9

}  // namespace pins
