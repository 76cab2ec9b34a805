#include "app.h"

#include "errors.h"
#include "messages.h"

namespace app {

using namespace protocol;

namespace {

// Commands that change state are executed once per seq; queries are always answered.
bool is_query(uint8_t type) {
  return type == kCmdHello || type == kCmdStatus || type == kCmdConfigGet;
}

bool in_drive_range(int16_t value) {
  return value >= -config::kOutputLimit && value <= config::kOutputLimit;
}

// [bytes] of a frame with a body of len bytes: seq, type, CRC, the COBS code byte, 0x00.
constexpr uint8_t frame_length(uint8_t len) { return static_cast<uint8_t>(len + 6); }

}  // namespace

Firmware::Firmware(hal::Hardware& hw, uint16_t capabilities, uint8_t reset_cause)
    : hw_(hw), capabilities_(capabilities), reset_cause_(reset_cause) {}

void Firmware::begin() {
  now_ms_ = hw_.now_ms();
  now_us_ = hw_.now_us();
  motion_held_ = false;
  motion_at_us_ = now_us_;
  // Safety first: the motors are released before anything else runs.
  drive_.reset(now_ms_);
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) {
    written_[p] = 0;
    hw_.write_motor(p, 0);
  }
  decoder_.reset();
  settings_.reset();
  safety_.reset(now_ms_, now_us_);
  telemetry_.set_period(0, now_ms_);
  uint16_t raw_left = 0;
  uint16_t raw_right = 0;
  hw_.read_encoders(&raw_left, &raw_right);
  odometer_.reset(raw_left, raw_right);
  counters_ = Counters();
  outbox_.reset();
  drops_to_report_ = 0;
  report_queued_ = false;
  event_seq_ = 0;
  session_ = false;
  have_last_ = false;
  last_seq_ = 0;
  last_type_ = 0;
  last_body_len_ = 0;
  const uint8_t centre = settings_.preset_deg(kLookCentre);
  pan_.reset(centre, now_ms_);
  hw_.write_servo(centre);
  send_event(kEventBoot, reset_cause_, 0);
  flush();
}

void Firmware::poll() {
  now_ms_ = hw_.now_ms();
  now_us_ = hw_.now_us();
  // 1. Everything received so far, in order. A STOP among it acts at once, before the
  //    outputs of this pass are written.
  for (uint8_t i = 0; i < config::kRxBytesPerPoll; ++i) {
    const int16_t byte = hw_.serial_read();
    if (byte < 0) break;
    ++counters_.rx_bytes;
    const Decoded d = decoder_.feed(static_cast<uint8_t>(byte));
    if (d == Decoded::kPacket) {
      on_packet(decoder_.packet());
      flush();  // a reply that fits goes out now, so the outbox holds only what cannot
    } else if (d == Decoded::kError) {
      on_frame_error(decoder_.error());
    }
  }
  // 2. The link watchdog overrides whatever the drive was told.
  if (safety_.link_expired(now_us_, settings_.watchdog_ms())) {
    stop_motors();
    have_last_ = false;  // a retried command after a trip must run again
    const uint16_t age = safety_.link_age_ms(now_ms_);
    send_event(kEventLinkLost, 0, static_cast<int16_t>(age > 0x7FFF ? 0x7FFF : age));
  }
  // 3. Ramps, then the outputs; nothing moves while a STOP may still be on its way behind
  //    the last motion command (everything received before this pass began is read).
  // Signed: the command may have been read after this pass began.
  if (motion_held_ && static_cast<int32_t>(now_us_ - motion_at_us_) < config::kStopGuardUs) {
    drive_.hold(now_ms_);
  } else {
    motion_held_ = false;
    drive_.update(now_ms_, settings_);
  }
  write_outputs();
  uint16_t raw_left = 0;
  uint16_t raw_right = 0;
  if (hw_.read_encoders(&raw_left, &raw_right)) {
    odometer_.update(raw_left, raw_right, drive_.side_direction(settings::kLeft, settings_),
                     drive_.side_direction(settings::kRight, settings_));
  }
  // 4. Servo settling, what waits to be sent, then telemetry (a sample: skipped, its seq
  //    used up, when anything waits or it does not fit).
  if (pan_.update(now_ms_)) send_event(kEventPanSettled, pan_.angle_deg(), 0);
  flush();
  if (telemetry_.due(now_ms_)) {
    const uint8_t seq = event_seq_++;
    if (idle_for(status_length())) {
      uint8_t body[kStatusBlockEncodersLen];
      status_block(body);
      write_frame(seq, kRepTelemetry, body, status_length());
    } else {
      ++counters_.unsolicited_dropped;
    }
  }
}

void Firmware::on_frame_error(uint8_t error) {
  if (error == kErrBadCrc) {
    ++counters_.crc_errors;
  } else {
    ++counters_.framing_errors;
  }
  // The frame's seq cannot be trusted: answer with seq 0, and only if it costs nothing.
  const uint8_t body[3] = {0, error, 0};
  if (idle_for(sizeof body)) write_frame(0, kRepNak, body, sizeof body);
}

void Firmware::on_packet(const Packet& p) {
  ++counters_.frames_ok;
  safety_.feed(now_ms_, hw_.now_us());  // now: its last byte has just been read
  const uint8_t expected = command_body_length(p.type);
  if (expected == kVariableLength) {
    ++counters_.command_errors;
    send_nak(p.seq, p.type, kErrUnknownType, 0);
    return;
  }
  if (p.body_len != expected) {
    ++counters_.command_errors;
    send_nak(p.seq, p.type, kErrBadLength, expected);
    return;
  }
  const bool duplicate = !is_query(p.type) && is_retry(p);
  // Stopping twice is harmless, so a retried STOP or ESTOP is always executed.
  if (duplicate && p.type != kCmdStop && p.type != kCmdEstop) {
    send_ack(p.seq, p.type, kAckDuplicate);
    return;
  }
  uint8_t detail = 0;
  const uint8_t error = execute(p, &detail);
  if (error != kErrNone) {
    ++counters_.command_errors;
    send_nak(p.seq, p.type, error, detail);
    return;
  }
  if (is_query(p.type)) return;  // answered inside execute()
  remember(p);
  send_ack(p.seq, p.type, duplicate ? kAckDuplicate : 0);
}

bool Firmware::is_retry(const Packet& p) const {
  if (!have_last_ || p.seq != last_seq_ || p.type != last_type_ ||
      p.body_len != last_body_len_ || p.body_len > kRememberedBody) {
    return false;
  }
  for (uint8_t i = 0; i < p.body_len; ++i) {
    if (p.body[i] != last_body_[i]) return false;
  }
  return true;
}

void Firmware::remember(const Packet& p) {
  have_last_ = true;
  last_seq_ = p.seq;
  last_type_ = p.type;
  last_body_len_ = p.body_len;
  for (uint8_t i = 0; i < p.body_len && i < kRememberedBody; ++i) last_body_[i] = p.body[i];
}

uint8_t Firmware::execute(const Packet& p, uint8_t* detail) {
  const uint8_t* b = p.body;
  switch (p.type) {
    case kCmdHello: {
      // A new session. Motion is allowed only from here: a board that has just rebooted
      // must not act on a retried DRIVE before its companion has configured it again.
      session_ = true;
      have_last_ = false;
      queue_reply(p.seq, kRepHelloInfo, nullptr, 0);
      return kErrNone;
    }
    case kCmdPing:
      return kErrNone;
    case kCmdDrive: {
      const int16_t left = get_i16(b);
      const int16_t right = get_i16(b + 2);
      if (!in_drive_range(left)) return kErrOutOfRange;  // detail 0
      if (!in_drive_range(right)) {
        *detail = 1;
        return kErrOutOfRange;
      }
      if (safety_.estop()) return kErrEstopActive;
      if (!session_) return kErrNoSession;
      drive_.set_sides(left, right);
      hold_for_stop();
      safety_.clear_watchdog_stopped();
      return kErrNone;
    }
    case kCmdStop:
      stop_motors();
      return kErrNone;
    case kCmdEstop:
      stop_motors();
      if (!safety_.estop()) {
        safety_.latch_estop();
        send_event(kEventEstopLatched, 0, 0);
      }
      return kErrNone;
    case kCmdEstopClear:
      safety_.clear_estop();
      return kErrNone;
    case kCmdPan: {
      const uint8_t angle = b[0];
      if (angle < settings_.servo_min_deg() || angle > settings_.servo_max_deg()) {
        return kErrOutOfRange;
      }
      move_servo(angle, now_ms_);
      return kErrNone;
    }
    case kCmdLook:
      if (b[0] > kLookRight) return kErrOutOfRange;
      move_servo(settings_.preset_deg(b[0]), now_ms_);
      return kErrNone;
    case kCmdConfigSet: {
      const uint8_t error = settings_.set(b[0], get_i16(b + 1));
      *detail = error == kErrBadKey ? b[0] : 1;
      return error;
    }
    case kCmdConfigGet: {
      int16_t value = 0;
      if (settings_.get(b[0], &value) != kErrNone) {
        *detail = b[0];
        return kErrBadKey;
      }
      uint8_t reply[3] = {b[0], 0, 0};
      put_i16(reply + 1, value);
      queue_reply(p.seq, kRepConfigValue, reply, sizeof reply);
      return kErrNone;
    }
    case kCmdStatus:
      queue_reply(p.seq, kRepStatusInfo, nullptr, 0);  // the state as of when it is sent
      return kErrNone;
    case kCmdTelemetry: {
      const uint16_t period = get_u16(b);
      if (period != 0 &&
          (period < config::kTelemetryPeriodMinMs || period > config::kTelemetryPeriodMaxMs)) {
        return kErrOutOfRange;
      }
      telemetry_.set_period(period, now_ms_);
      return kErrNone;
    }
    case kCmdMotorTest: {
      const int16_t value = get_i16(b + 1);
      if (b[0] >= config::kMotorPorts) return kErrOutOfRange;
      if (!in_drive_range(value)) {
        *detail = 1;
        return kErrOutOfRange;
      }
      if (safety_.estop()) return kErrEstopActive;
      if (!session_) return kErrNoSession;
      drive_.set_motor_test(b[0], value);
      hold_for_stop();
      return kErrNone;
    }
    case kCmdConfigReset:
      settings_.reset();
      return kErrNone;
    case kCmdBye:
      // A normal end: stopped, telemetry off, no motion before the next HELLO, and the
      // silence that follows is not a link loss (no trip, no LINK_LOST).
      stop_motors();
      telemetry_.set_period(0, now_ms_);
      safety_.end_session();
      session_ = false;
      return kErrNone;
    default:
      return kErrUnknownType;  // unreachable: command_body_length() screened the type
  }
}

void Firmware::hold_for_stop() {
  motion_held_ = true;
  motion_at_us_ = hw_.now_us();  // now: the frame's last byte has just been read
}

void Firmware::stop_motors() {
  drive_.stop_now();
  motion_held_ = false;
  write_outputs();
}

void Firmware::write_outputs() {
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) {
    const int16_t value = drive_.output(p);
    if (value == written_[p]) continue;  // AFMotor's latch update is slow: skip no-ops
    written_[p] = value;
    hw_.write_motor(p, value);
  }
}

void Firmware::move_servo(uint8_t angle_deg, uint32_t now_ms) {
  pan_.command(angle_deg, now_ms, settings_.pan_settle_ms());
  hw_.write_servo(angle_deg);
}

void Firmware::queue_reply(uint8_t seq, uint8_t type, const uint8_t* body, uint8_t len) {
  outbox::Entry e = {type, seq, {0, 0, 0, 0}};
  for (uint8_t i = 0; i < len; ++i) e.arg[i] = body[i];
  if (outbox_.push(e)) return;
  ++counters_.replies_dropped;
  if (drops_to_report_ < 0x7FFF) ++drops_to_report_;
}

void Firmware::send_ack(uint8_t seq, uint8_t type, uint8_t flags) {
  const uint8_t body[2] = {type, flags};
  queue_reply(seq, kRepAck, body, sizeof body);
}

void Firmware::send_nak(uint8_t seq, uint8_t type, uint8_t error, uint8_t detail) {
  const uint8_t body[3] = {type, error, detail};
  queue_reply(seq, kRepNak, body, sizeof body);
}

void Firmware::send_event(uint8_t event, uint8_t arg8, int16_t arg16) {
  outbox::Entry e = {kRepEvent, event_seq_++, {event, arg8, 0, 0}};
  put_i16(e.arg + 2, arg16);
  if (!outbox_.push(e)) ++counters_.unsolicited_dropped;
}

void Firmware::flush() {
  while (!outbox_.empty() && write_entry(outbox_.front())) outbox_.pop();
  // One report at a time, counting up to when it is sent: on a line that stays saturated
  // the reports then take one place in the outbox, never the places of the replies.
  if (drops_to_report_ > 0 && !report_queued_ && !outbox_.full()) {
    send_event(kEventRepliesDropped, 0, 0);  // arg16 is filled in when it is sent
    report_queued_ = true;
    while (!outbox_.empty() && write_entry(outbox_.front())) outbox_.pop();
  }
}

bool Firmware::write_entry(const outbox::Entry& e) {
  uint8_t len;
  switch (e.type) {
    case kRepAck: len = 2; break;
    case kRepEvent: len = 4; break;
    case kRepHelloInfo: len = kHelloInfoLen; break;
    case kRepStatusInfo: len = status_length(); break;
    default: len = 3; break;  // NAK, CONFIG_VALUE
  }
  if (hw_.serial_tx_room() < frame_length(len)) return false;
  uint8_t body[kStatusBlockEncodersLen];
  const uint8_t* from = e.arg;
  if (e.type == kRepEvent && e.arg[0] == kEventRepliesDropped) {
    body[0] = kEventRepliesDropped;
    body[1] = 0;
    put_i16(body + 2, static_cast<int16_t>(drops_to_report_));
    drops_to_report_ = 0;
    report_queued_ = false;
    from = body;
  } else if (e.type == kRepHelloInfo) {
    body[0] = config::kProtocolVersion;
    body[1] = config::kFirmwareMajor;
    body[2] = config::kFirmwareMinor;
    body[3] = config::kFirmwarePatch;
    put_u16(body + 4, static_cast<uint16_t>(capabilities_ | kCapGoodbye));
    body[6] = reset_cause_;
    body[7] = config::kMaxBody;
    from = body;
  } else if (e.type == kRepStatusInfo) {
    status_block(body);
    from = body;
  }
  write_frame(e.seq, e.type, from, len);
  return true;
}

bool Firmware::idle_for(uint8_t len) {
  return outbox_.empty() && hw_.serial_tx_room() >= frame_length(len);
}

void Firmware::write_frame(uint8_t seq, uint8_t type, const uint8_t* body, uint8_t len) {
  uint8_t frame[config::kMaxFrame];
  hw_.serial_write(frame, encode_frame(seq, type, body, len, frame));
}

uint8_t Firmware::status_length() const {
  return (capabilities_ & kCapEncoders) ? kStatusBlockEncodersLen : kStatusBlockLen;
}

void Firmware::status_block(uint8_t* body) {
  telemetry::Snapshot s;
  s.uptime_ms = now_ms_;
  s.target_left = drive_.target_left();
  s.target_right = drive_.target_right();
  for (uint8_t p = 0; p < config::kMotorPorts; ++p) s.output[p] = drive_.output(p);
  s.servo_deg = pan_.angle_deg();
  s.flags = static_cast<uint8_t>((pan_.settled() ? kFlagPanSettled : 0) |
                                 (safety_.estop() ? kFlagEstop : 0) |
                                 (safety_.link_ok() ? kFlagLinkOk : 0) |
                                 (safety_.watchdog_stopped() ? kFlagWatchdogStopped : 0) |
                                 (drive_.motor_test_active() ? kFlagMotorTest : 0) |
                                 (telemetry_.on() ? kFlagTelemetryOn : 0));
  s.link_age_ms = safety_.link_age_ms(now_ms_);
  s.frames_ok = counters_.frames_ok;
  s.crc_errors = counters_.crc_errors;
  s.framing_errors = counters_.framing_errors;
  s.command_errors = counters_.command_errors;
  s.watchdog_trips = safety_.trips();
  s.rx_bytes = counters_.rx_bytes;
  s.has_encoders = (capabilities_ & kCapEncoders) != 0;
  s.ticks_left = odometer_.left();
  s.ticks_right = odometer_.right();
  telemetry::encode_status(s, body);
}

}  // namespace app
