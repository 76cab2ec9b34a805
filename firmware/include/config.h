// floorbot firmware tunables: every number with its unit and range.
// Wire-visible defaults and limits are documented in docs/protocol.md §7; keep them equal.
#pragma once

#include <stdint.h>

namespace config {

// --- identity -------------------------------------------------------------------------
constexpr uint8_t kProtocolVersion = 1;  // docs/protocol.md version
constexpr uint8_t kFirmwareMajor = 0;
constexpr uint8_t kFirmwareMinor = 1;
constexpr uint8_t kFirmwarePatch = 0;

// --- serial link ----------------------------------------------------------------------
constexpr uint32_t kBaudRate = 115200;  // [baud], 8N1
constexpr uint8_t kMaxBody = 48;        // [bytes] largest message body
constexpr uint8_t kPacketOverhead = 4;  // [bytes] seq + type + crc16
constexpr uint8_t kMaxPacket = kMaxBody + kPacketOverhead;  // [bytes] decoded packet
// COBS adds one code byte per started block of 254 bytes; a packet this short has one.
constexpr uint8_t kMaxEncoded = kMaxPacket + 1;  // [bytes] frame before its 0x00
constexpr uint8_t kMaxFrame = kMaxEncoded + 1;   // [bytes] frame with its 0x00 delimiter
// A receiver that accumulates this many bytes without a delimiter rejects the frame.
constexpr uint8_t kTooLongAt = kMaxEncoded + 1;  // [bytes]
// Bytes drained from the UART per main-loop pass, so outputs are refreshed even when a
// stream of bytes never pauses. The Uno's receive buffer holds 64.
constexpr uint8_t kRxBytesPerPoll = 64;  // [bytes]

// Replies and events that wait for room in the UART's transmit buffer (firmware/lib/outbox).
// A companion that waits for each reply never has more than two waiting (a reply and an
// event); the rest absorbs a burst of pipelined commands. Beyond it, replies are dropped and
// reported (EVENT REPLIES_DROPPED).
constexpr uint8_t kOutboxEntries = 16;  // [frames], 6 bytes of RAM each

// A DRIVE or MOTOR_TEST moves nothing for this long after it is read: a STOP written right
// behind it (6 bytes, 521 us of line) is then read first and wins (docs/protocol.md §6).
// Shorter than the shortest motion command (MOTOR_TEST, 9 bytes: 781 us), so a stream of
// them back to back still moves the robot.
constexpr uint16_t kStopGuardUs = 700;  // [us]
constexpr uint32_t kByteTenthsUs = 10u * 10000000u / kBaudRate;  // [0.1 us] one 8N1 byte

static_assert(kMaxPacket < 254, "packets must fit one COBS block");
static_assert(kStopGuardUs * 10u > 6u * kByteTenthsUs, "a STOP frame must arrive in the guard");
static_assert(kStopGuardUs * 10u < 9u * kByteTenthsUs, "motion streams must not be held forever");
static_assert(kOutboxEntries > 0 && (kOutboxEntries & (kOutboxEntries - 1)) == 0,
              "the outbox ring indexes with a mask");
static_assert(kMaxFrame <= 64, "a frame must fit the Uno's 64-byte serial buffers");

// --- drive ----------------------------------------------------------------------------
constexpr uint8_t kMotorPorts = 4;     // AFMotor ports M1..M4
constexpr int16_t kOutputLimit = 255;  // [PWM units] AFMotor setSpeed() range, signed here

// --- configuration keys: defaults and ranges (docs/protocol.md §7) --------------------
constexpr int16_t kRampRateDefault = 600;  // [units/s] 0 -> 255 in 425 ms ("gradually")
constexpr int16_t kRampRateMin = 1;
constexpr int16_t kRampRateMax = 5000;
constexpr int16_t kWatchdogMsDefault = 250;  // [ms] link watchdog timeout
constexpr int16_t kWatchdogMsMin = 50;
constexpr int16_t kWatchdogMsMax = 2000;
constexpr int16_t kTrimPctDefault = 100;  // [%] per-side scale of the target
constexpr int16_t kTrimPctMin = 50;
constexpr int16_t kTrimPctMax = 150;
constexpr int16_t kServoMinDegDefault = 0;  // [deg]
constexpr int16_t kServoMaxDegDefault = 180;  // [deg]
constexpr int16_t kServoDegLimit = 180;  // [deg] what a hobby servo accepts
constexpr int16_t kPanCentreDegDefault = 115;  // [deg] seed 002: centre
constexpr int16_t kPanLeftDegDefault = 170;    // [deg] seed 002: lookLeft
constexpr int16_t kPanRightDegDefault = 50;    // [deg] seed 002: lookRight
constexpr int16_t kPanSettleMsDefault = 500;   // [ms] seed 002 waits 500 ms after a turn
constexpr int16_t kPanSettleMsMax = 5000;
constexpr int16_t kMaxOutputDefault = kOutputLimit;  // [PWM units] cap on every port
// 0 would leave every DRIVE ACKed and nothing moving: the smallest cap is 1.
constexpr int16_t kMaxOutputMin = 1;  // [PWM units]

// The link watchdog trips this much before WATCHDOG_MS, so that the motors are stopped
// within WATCHDOG_MS of the last frame's arrival: that frame is read up to one main-loop
// pass after it arrived, and the stop is written up to one pass after the trip is due. A
// pass takes about 80 us idle and well under 0.5 ms with traffic (bench/firmware_link.py
// measures the whole path from the line: 249.1-249.2 ms for WATCHDOG_MS 250).
constexpr int32_t kWatchdogEarlyUs = 1000;  // [us]

static_assert(kWatchdogMsDefault <= 250, "the link watchdog must stop the robot within 250 ms");
static_assert(kWatchdogEarlyUs < kWatchdogMsMin * 1000L / 10, "early by a small fraction");
static_assert(kPanLeftDegDefault <= kServoDegLimit && kPanRightDegDefault >= 0,
              "pan presets must be servo angles");

// --- telemetry ------------------------------------------------------------------------
constexpr uint16_t kTelemetryPeriodMinMs = 20;    // [ms] fastest telemetry rate (50 Hz)
constexpr uint16_t kTelemetryPeriodMaxMs = 5000;  // [ms]

// --- hardware watchdog (Uno build) ----------------------------------------------------
// The AVR watchdog resets a firmware whose main loop stops for this long. Nothing in the
// loop waits (not even for the transmit buffer: see the outbox), so any pass is far shorter.
constexpr uint16_t kHardwareWatchdogMs = 1000;  // [ms], WDTO_1S

}  // namespace config
