// CI-ONLY: declarations of the public API of the Adafruit Motor Shield v1 library (AFMotor),
// for type-checking firmware/src/adapter_afmotor.cpp offline (tools/check-real-adapter),
// where the library cannot be downloaded. NOT the library: nothing here is defined, and
// this folder must never be on the include path of a build that links.
//
// Declares only what floorbot may use (DC motors), with the values of the library's
// AFMotor.h for the ATmega328P; the stepper API is left out on purpose.
#ifndef FLOORBOT_CI_ONLY_AFMOTOR_H
#define FLOORBOT_CI_ONLY_AFMOTOR_H

#include <avr/io.h>
#include <inttypes.h>

// Timer 2 prescaler for motors M1/M2 (PWM frequency). Unparenthesised as in the library.
#define MOTOR12_64KHZ _BV(CS20)
#define MOTOR12_8KHZ _BV(CS21)
#define MOTOR12_2KHZ _BV(CS21) | _BV(CS20)
#define MOTOR12_1KHZ _BV(CS22)

// Timer 0 prescaler for motors M3/M4 (PWM frequency).
#define MOTOR34_64KHZ _BV(CS00)
#define MOTOR34_8KHZ _BV(CS01)
#define MOTOR34_1KHZ _BV(CS01) | _BV(CS00)

#define DC_MOTOR_PWM_RATE MOTOR34_8KHZ

// Commands for AF_DCMotor::run().
#define FORWARD 1
#define BACKWARD 2
#define BRAKE 3
#define RELEASE 4

class AF_DCMotor {
 public:
  // motornum: 1..4 (M1..M4); freq: one of the MOTORxx_ rates above.
  AF_DCMotor(uint8_t motornum, uint8_t freq = DC_MOTOR_PWM_RATE);
  // FORWARD, BACKWARD, BRAKE or RELEASE.
  void run(uint8_t);
  // PWM duty 0..255.
  void setSpeed(uint8_t);
};

#endif  // FLOORBOT_CI_ONLY_AFMOTOR_H
