// The floorbot firmware, hardware-independent: reads frames from the serial port,
// executes commands, runs the safety checks, ramps and sequencing, and reports back.
// An adapter (firmware/src/) constructs one, calls begin() once and poll() forever.
#pragma once

#include <stdint.h>

#include "drive.h"
#include "frame.h"
#include "hal.h"
#include "outbox.h"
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
  uint16_t replies_dropped;      // replies the outbox had no room for (reported by EVENT)
  uint16_t unsolicited_dropped;  // telemetry and events not sent (gaps in their seq)
};

// [bytes] of a command's body kept to recognise its retry: the longest body of a command
// that changes state (DRIVE). A longer one is never taken for a retry.
constexpr uint8_t kRememberedBody = 4;

class Firmware {
 public:
  // capabilities: protocol::Capability bits of this build; reset_cause: MCUSR at boot.
  Firmware(hal::Hardware& hw, uint16_t capabilities, uint8_t reset_cause);

  // The boot path, also after a watchdog reset: every module re-initialised, motors
  // off, servo at the centre preset, then an EVENT BOOT.
  void begin();

  // One main-loop pass: drain received bytes and execute what they complete, then the
  // link watchdog, ramps, servo settling and telemetry. It never waits for the line:
  // frames go to the transmit buffer only when they fit, and wait in the outbox until then.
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
  // True when p is the last executed command again: same seq, type and body.
  bool is_retry(const protocol::Packet& p) const;
  void remember(const protocol::Packet& p);
  // Executes a command whose body length is right; returns kErrNone or the NAK error
  // (with *detail set). Replies other than ACK are sent from inside.
  uint8_t execute(const protocol::Packet& p, uint8_t* detail);
  // Starts the STOP guard for a motion command just executed.
  void hold_for_stop();
  void stop_motors();
  void write_outputs();
  // Queues a reply (body: its first len <= 4 bytes, or none for HELLO_INFO and
  // STATUS_INFO, rendered when sent); a reply the outbox has no room for is dropped,
  // counted and reported by the next EVENT REPLIES_DROPPED.
  void queue_reply(uint8_t seq, uint8_t type, const uint8_t* body, uint8_t len);
  void send_ack(uint8_t seq, uint8_t type, uint8_t flags);
  void send_nak(uint8_t seq, uint8_t type, uint8_t error, uint8_t detail);
  // Events take the next unsolicited seq even when dropped, so the companion sees the gap.
  void send_event(uint8_t event, uint8_t arg8, int16_t arg16);
  // Moves outbox frames to the transmit buffer while they fit, and files a drop report
  // when replies were dropped and none waits yet.
  void flush();
  // Writes an outbox entry as a frame if the transmit buffer has room; false if not.
  bool write_entry(const outbox::Entry& e);
  // True when nothing waits in the outbox and a frame with a len-byte body fits at once:
  // frame-level NAKs and telemetry are sent only then (never worth a wait or a place).
  bool idle_for(uint8_t len);
  void write_frame(uint8_t seq, uint8_t type, const uint8_t* body, uint8_t len);
  // [bytes] of this build's status block (with or without encoder ticks).
  uint8_t status_length() const;
  // The status block as of now into body (status_length() bytes).
  void status_block(uint8_t* body);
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
  outbox::Outbox outbox_;
  Counters counters_;
  uint16_t drops_to_report_;               // replies dropped since the last report
  bool report_queued_;                     // an EVENT REPLIES_DROPPED waits in the outbox
  int16_t written_[config::kMotorPorts];  // what each port was last written with
  uint8_t event_seq_;                      // counter of unsolicited frames
  bool session_;                           // a HELLO arrived since boot: motion allowed
  // The last command executed, to tell a retry (the same packet again) from a new one.
  bool have_last_;                         // last_* hold an executed command
  uint8_t last_seq_;
  uint8_t last_type_;
  uint8_t last_body_len_;
  uint8_t last_body_[kRememberedBody];  // the longest state-changing body (DRIVE) is 4
  uint32_t now_ms_;                        // time of the current pass
  uint32_t now_us_;                        // [us] the same, finer
  bool motion_held_;                       // a motion command waits out the STOP guard
  uint32_t motion_at_us_;                  // [us] when that command was read
};

}  // namespace app
