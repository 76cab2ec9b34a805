// CI-ONLY: declarations of the public API of the Arduino Servo library, for type-checking
// firmware/src/adapter_afmotor.cpp offline (tools/check-real-adapter), where the library
// cannot be downloaded. NOT the library: nothing here is defined, and this folder must
// never be on the include path of a build that links.
#ifndef FLOORBOT_CI_ONLY_SERVO_H
#define FLOORBOT_CI_ONLY_SERVO_H

#include <inttypes.h>

#define MIN_PULSE_WIDTH 544       // shortest pulse sent to a servo [us]
#define MAX_PULSE_WIDTH 2400      // longest pulse sent to a servo [us]
#define DEFAULT_PULSE_WIDTH 1500  // pulse width when a servo is attached [us]

class Servo {
 public:
  Servo();
  // Attaches the pin to a free channel; returns the channel number.
  uint8_t attach(int pin);
  // As attach(pin), with the pulse widths [us] for 0 and 180 degrees.
  uint8_t attach(int pin, int min, int max);
  void detach();
  // Below 200: an angle [deg]; otherwise a pulse width [us].
  void write(int value);
  // Pulse width [us].
  void writeMicroseconds(int value);
  // Last written position as an angle [deg], 0..180.
  int read();
  // Last written pulse width [us].
  int readMicroseconds();
  bool attached();
};

#endif  // FLOORBOT_CI_ONLY_SERVO_H
