// Arduino entry points: the adapter, the portable firmware, and the AVR watchdog.
// All logic lives in firmware/lib/ (portable, tested on the host); this file only wires.
#include <Arduino.h>
#include <avr/wdt.h>

#include "adapter.h"
#include "app.h"
#include "config.h"
#include "messages.h"

// MCUSR as it was at reset, saved before the C runtime starts (avr-libc's recipe for
// reading the reset cause and for stopping a watchdog that survived its own reset).
// Note: the Uno's Optiboot bootloader clears MCUSR before the sketch runs, so on a stock
// Uno this reads 0 unless the board was flashed without a bootloader.
uint8_t g_reset_cause __attribute__((section(".noinit")));
void save_reset_cause() __attribute__((naked, used, section(".init3")));
void save_reset_cause() {
  g_reset_cause = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

namespace {

app::Firmware* g_firmware = nullptr;

static_assert(config::kHardwareWatchdogMs == 1000, "WDTO_1S below must match config.h");

}  // namespace

void setup() {
  hal::Hardware& hw = adapter::begin();
  static app::Firmware firmware(hw, adapter::capabilities() | protocol::kCapHwWatchdog,
                                g_reset_cause);
  g_firmware = &firmware;
  firmware.begin();
  wdt_enable(WDTO_1S);
}

void loop() {
  wdt_reset();
  g_firmware->poll();
}
