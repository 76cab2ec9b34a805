// The floorbot firmware, hardware-independent: reads frames from the serial port,
// executes commands, runs the safety checks, ramps and sequencing, and reports back.
// An adapter (firmware/src/) constructs one, calls begin() once and poll() forever.
#pragma once

#include <stdint.h>

#include "drive.h"
#include "frame.h"
#include "hal.h"
#include "pan.h"
#include "safety.h"
#include "settings.h"
#include "telemetry.h"

namespace app {

// Error counters of the status block (each wraps).
struct Counters {
  uint16_t frames_ok;
  uint16_t crc_errors;
  uint16_t framing_errors;
  uint16_t command_errors;
  uint32_t rx_bytes;
};

class Firmware {
 public:
  // capabilities: protocol::Capability bits of this build; reset_cause: MCUSR at boot.
  Firmware(hal::Hardware& hw, uint16_t capabilities, uint8_t reset_cause);

  // The boot path, also after a watchdog reset: every module re-initialised, motors
  // off, servo at the centre preset, then an EVENT BOOT.
  void begin();

  // One main-loop pass: drain received bytes and execute what they complete, then the
  // link watchdog, ramps, servo settling and telemetry.
  void poll();

  // Read-only views for tests and adapters.
  const drive::Drive& drive() const { return drive_; }
  const pan::Pan& pan() const { return pan_; }
  const safety::Safety& safety() const { return safety_; }
  const settings::Settings& settings() const { return settings_; }
  const Counters& counters() const { return counters_; }

 private:
  void on_frame_error(uint8_t error);
  void on_packet(const protocol::Packet& p);
  // Executes a command whose body length is right; returns kErrNone or the NAK error
  // (with *detail set). Replies other than ACK are sent from inside.
  uint8_t execute(const protocol::Packet& p, uint8_t* detail);
  void stop_motors();
  void write_outputs();
  void send(uint8_t seq, uint8_t type, const uint8_t* body, uint8_t len);
  // Unsolicited frames are sent only when they fit without waiting.
  void send_unsolicited(uint8_t type, const uint8_t* body, uint8_t len);
  void send_ack(uint8_t seq, uint8_t type, uint8_t flags);
  void send_nak(uint8_t seq, uint8_t type, uint8_t error, uint8_t detail);
  void send_event(uint8_t event, uint8_t arg8, int16_t arg16);
  // STATUS_INFO answers seq; TELEMETRY is unsolicited (seq is ignored).
  void send_status(uint8_t seq, uint8_t type);
  void move_servo(uint8_t angle_deg, uint32_t now_ms);

  hal::Hardware& hw_;
  const uint16_t capabilities_;
  const uint8_t reset_cause_;
  protocol::FrameDecoder decoder_;
  settings::Settings settings_;
  drive::Drive drive_;
  pan::Pan pan_;
  safety::Safety safety_;
  telemetry::Schedule telemetry_;
  telemetry::Odometer odometer_;
  Counters counters_;
  int16_t written_[config::kMotorPorts];  // what each port was last written with
  uint8_t event_seq_;                      // counter of unsolicited frames
  bool session_;                           // a HELLO arrived since boot: motion allowed
  bool have_last_;                         // last_seq_/last_type_ hold an executed command
  uint8_t last_seq_;
  uint8_t last_type_;
  uint32_t now_ms_;                        // time of the current pass
};

}  // namespace app
