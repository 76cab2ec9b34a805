// Message types, body layouts and little-endian field access (docs/protocol.md §3).
#pragma once

#include <stdint.h>

namespace protocol {

// Commands, companion -> firmware.
enum Command : uint8_t {
  kCmdHello = 0x01,        // u8 protocol_version
  kCmdPing = 0x02,         // -
  kCmdDrive = 0x03,        // i16 left, i16 right  [-255..255]
  kCmdStop = 0x04,         // -
  kCmdEstop = 0x05,        // -
  kCmdEstopClear = 0x06,   // -
  kCmdPan = 0x07,          // u8 angle [deg]
  kCmdLook = 0x08,         // u8 preset (Look)
  kCmdConfigSet = 0x09,    // u8 key, i16 value
  kCmdConfigGet = 0x0A,    // u8 key
  kCmdStatus = 0x0B,       // -
  kCmdTelemetry = 0x0C,    // u16 period [ms], 0 = off
  kCmdMotorTest = 0x0D,    // u8 port (0..3 = M1..M4), i16 value [-255..255]
  kCmdConfigReset = 0x0E,  // -
  kCmdBye = 0x0F,          // -  (a normal end of the session)
};

// Replies and unsolicited frames, firmware -> companion.
enum Reply : uint8_t {
  kRepAck = 0x80,          // u8 acked_type, u8 flags (AckFlag)
  kRepNak = 0x81,          // u8 rejected_type, u8 error, u8 detail
  kRepHelloInfo = 0x82,    // u8 proto, u8 major, u8 minor, u8 patch, u16 caps, u8 reset, u8 max_body
  kRepConfigValue = 0x83,  // u8 key, i16 value
  kRepStatusInfo = 0x84,   // status block
  kRepTelemetry = 0x85,    // status block, unsolicited
  kRepEvent = 0x86,        // u8 event, u8 arg8, i16 arg16, unsolicited
};

enum Look : uint8_t { kLookCentre = 0, kLookLeft = 1, kLookRight = 2 };

enum AckFlag : uint8_t { kAckDuplicate = 0x01 };

enum Event : uint8_t {
  kEventPanSettled = 1,    // arg8 = angle [deg]
  kEventLinkLost = 2,      // arg16 = ms since the last valid frame
  kEventEstopLatched = 3,  //
  kEventBoot = 4,          // arg8 = reset cause (MCUSR)
  kEventRepliesDropped = 5,  // arg16 = replies dropped since the last such event (saturating)
};

enum Capability : uint16_t {
  kCapEncoders = 0x0001,    // the status block carries wheel ticks
  kCapSimulated = 0x0002,   // motors and servo are simulated (host or simavr build)
  kCapHwWatchdog = 0x0004,  // the AVR watchdog resets a hung firmware
  kCapMotorTest = 0x0008,   // MOTOR_TEST is implemented
  kCapGoodbye = 0x0010,     // BYE is implemented (every build of this core)
};

// Status block flags (byte 17).
enum StatusFlag : uint8_t {
  kFlagPanSettled = 0x01,
  kFlagEstop = 0x02,
  kFlagLinkOk = 0x04,
  kFlagWatchdogStopped = 0x08,
  kFlagMotorTest = 0x10,
  kFlagTelemetryOn = 0x20,
};

constexpr uint8_t kStatusBlockLen = 34;          // [bytes] without encoders
constexpr uint8_t kStatusBlockEncodersLen = 42;  // [bytes] with encoders
constexpr uint8_t kHelloInfoLen = 8;             // [bytes]
constexpr uint8_t kVariableLength = 0xFF;        // marker in body_length_for()

// Body length a command must have, or kVariableLength for a type that is not a command.
uint8_t command_body_length(uint8_t type);

// Little-endian field access; the body is a byte array with no alignment.
inline uint16_t get_u16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}
inline int16_t get_i16(const uint8_t* p) { return static_cast<int16_t>(get_u16(p)); }
inline void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void put_i16(uint8_t* p, int16_t v) { put_u16(p, static_cast<uint16_t>(v)); }
inline void put_u32(uint8_t* p, uint32_t v) {
  put_u16(p, static_cast<uint16_t>(v));
  put_u16(p + 2, static_cast<uint16_t>(v >> 16));
}
inline void put_i32(uint8_t* p, int32_t v) { put_u32(p, static_cast<uint32_t>(v)); }
inline uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(get_u16(p)) | (static_cast<uint32_t>(get_u16(p + 2)) << 16);
}

}  // namespace protocol
