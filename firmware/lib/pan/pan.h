// Pan servo sequencing: a commanded angle and when the camera is settled at it.
#pragma once

#include <stdint.h>

namespace pan {

class Pan {
 public:
  Pan() { reset(0, 0); }

  // Holds angle_deg, settled (at boot the servo is written before anything looks).
  void reset(uint8_t angle_deg, uint32_t now_ms);

  // Moves to angle_deg (range-checked by the caller). The camera counts as settled
  // settle_ms later; a move to the angle already held and settled stays settled (the
  // next update() still reports it, so every PAN gets its PAN_SETTLED event).
  void command(uint8_t angle_deg, uint32_t now_ms, uint16_t settle_ms);

  // Returns true once per command, at the first update() at or after it has settled.
  bool update(uint32_t now_ms);

  uint8_t angle_deg() const { return angle_deg_; }
  bool settled() const { return settled_; }

 private:
  uint8_t angle_deg_;
  bool settled_;
  bool report_pending_;  // a PAN_SETTLED event is owed
  uint32_t moved_at_ms_;
  uint16_t settle_ms_;
};

}  // namespace pan
