/* The floorbot firmware built for the host, as a C library: the same portable core
 * (firmware/lib/) that runs on the Uno, on a virtual board whose clock, UART and outputs
 * the caller drives. The Python simulator loads it (companion/floorbot/sim/firmware.py)
 * so the simulated motors move only by what this code decides from the companion's bytes.
 *
 * Plain C declarations only: cffi parses this file.
 */
#ifndef FLOORBOT_FB_HOST_H
#define FLOORBOT_FB_HOST_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fb_host fb_host;

/* A board running the firmware, booted at time 0 ms. capabilities: protocol bits that
 * this virtual board reports (SIMULATED is always added). */
fb_host* fb_host_new(uint16_t capabilities);
void fb_host_free(fb_host* host);

/* Resets the board (as a watchdog reset would): every module re-initialised at now_ms. */
void fb_host_reset(fb_host* host);

/* Bytes arriving on the UART. The Uno's receive buffer holds 64 bytes; bytes that do not
 * fit are lost (counted by fb_host_rx_overruns). Returns the bytes accepted. */
size_t fb_host_receive(fb_host* host, const uint8_t* data, size_t len);

/* Runs the main loop once per millisecond of virtual time until until_ms [ms]. */
void fb_host_run(fb_host* host, uint32_t until_ms);

/* Copies out up to cap bytes the firmware has transmitted; returns how many. */
size_t fb_host_transmitted(fb_host* host, uint8_t* out, size_t cap);

/* What the four motor ports (M1..M4, -255..255, + = FORWARD) and the servo [deg] are
 * driven with now. */
void fb_host_outputs(const fb_host* host, int16_t* motors4, uint8_t* servo_deg);

/* The side targets the firmware holds now (-255..255, before trim), as set by the last
 * DRIVE it executed. */
void fb_host_targets(const fb_host* host, int16_t* left, int16_t* right);

/* [ms] the virtual clock. */
uint32_t fb_host_now_ms(const fb_host* host);

/* Bytes lost because the receive buffer was full. */
uint32_t fb_host_rx_overruns(const fb_host* host);

/* Raw encoder edge counts the board's encoders report (only with capability ENCODERS). */
void fb_host_set_encoders(fb_host* host, uint16_t left, uint16_t right);

#ifdef __cplusplus
}
#endif

#endif /* FLOORBOT_FB_HOST_H */
