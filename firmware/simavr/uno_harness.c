/* uno_harness: runs the floorbot Uno firmware ELF (env uno_sim) in simavr with UART0 on a
 * pseudo-terminal, and reports what the simulated motor shield and servo are driven with.
 *
 * stdout, one line each, flushed at once:
 *   PTY <path>                          the pseudo-terminal to open at 115200 8N1
 *   IO <t_us> <m1> <m2> <m3> <m4> <servo_deg>   whenever the outputs change (t = AVR time)
 *   RX <t_us> <delivered> <overrun> <refused>   the line's byte counts since start, after
 *                                       every 0x00 the UART received (t = when the
 *                                       firmware could first read it) and after losses
 *   END <state>                         when the simulation stops
 *
 * The firmware's sim adapter keeps the outputs in the RAM block `floorbot_sim_io`
 * (firmware/src/adapter_sim.cpp); the harness finds it by its ELF symbol and looks at it
 * after every instruction, skipping the moments when the block's `writing` flag says a
 * write is half done (a 16-bit store is two instructions). The AVR is paced to wall-clock
 * time (--fast lifts that), so a client's timeouts mean what they say.
 *
 * The pseudo-terminal is bridged here, in the simulation thread, rather than with simavr's
 * uart_pty part: that part's thread stalls for good after a burst of a few kilobytes
 * (its XON never comes back, simavr 1.6). Here the line behaves as a real one: received
 * bytes enter the AVR's UART one per byte time (10 bits at 115200 baud) whenever the
 * client has written any, and never wait for the firmware. The receiver holds what a real
 * ATmega328P holds: a byte that arrives while its 2-byte receive FIFO and its shift
 * register are full is lost (a data overrun) and counted as `overrun`; a byte that arrives
 * while the receiver is off (before Serial.begin()) is counted as `refused`. Bytes the
 * Arduino core's 64-byte receive ring had no room for are the firmware's own loss: the
 * firmware's rx_bytes counter against `delivered` tells those.
 *
 * simavr's UART model is corrected in one respect: it times every byte as 11 bits (it
 * always counts a parity bit), so its receiver would take bytes 10 % slower than an 8N1
 * line brings them and overrun on any long stream. The harness sets its byte time to the
 * 8N1 frame of the baud rate the firmware configured.
 *
 * usage: uno_harness [--fast] [--link PATH] firmware.elf
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_irq.h"
#include "sim_io.h"
#include <pty.h>
#include <termios.h>

#define SIM_IO_SYMBOL "floorbot_sim_io"
#define SIM_IO_SIZE 17
#define SIM_IO_VERSION 2
/* Offsets in FloorbotSimIo (firmware/src/adapter_sim.cpp). */
#define SIM_IO_SERVO 5
#define SIM_IO_MOTORS 6 /* 4 x int16, little-endian */
#define SIM_IO_WRITING 16
#define AVR_DATA_OFFSET 0x800000u /* avr-gcc's address space of SRAM in the ELF */

static volatile sig_atomic_t g_stop = 0;
static void on_signal(int sig) { (void)sig; g_stop = 1; }

/* Address of `name` in AVR data space, or -1. */
static long find_symbol(const char *path, const char *name) {
  long found = -1;
  if (elf_version(EV_CURRENT) == EV_NONE) return -1;
  int fd = open(path, O_RDONLY);
  if (fd < 0) return -1;
  Elf *elf = elf_begin(fd, ELF_C_READ, NULL);
  Elf_Scn *scn = NULL;
  while (elf && found < 0 && (scn = elf_nextscn(elf, scn)) != NULL) {
    GElf_Shdr shdr;
    if (!gelf_getshdr(scn, &shdr) || shdr.sh_type != SHT_SYMTAB) continue;
    Elf_Data *data = elf_getdata(scn, NULL);
    size_t count = shdr.sh_entsize ? shdr.sh_size / shdr.sh_entsize : 0;
    for (size_t i = 0; i < count; ++i) {
      GElf_Sym sym;
      if (!gelf_getsym(data, (int)i, &sym)) continue;
      const char *sname = elf_strptr(elf, shdr.sh_link, sym.st_name);
      if (sname && strcmp(sname, name) == 0) {
        found = (long)(sym.st_value - AVR_DATA_OFFSET);
        break;
      }
    }
  }
  if (elf) elf_end(elf);
  close(fd);
  return found;
}

static double wall_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int16_t rd16(const uint8_t *p) { return (int16_t)(p[0] | (p[1] << 8)); }

/* --- the serial line between the pty and UART0 -------------------------------------- */

#define LINE_BUFFER 4096
/* What the board sends waits here for the client: on a real Uno the 16U2's USB buffer and
 * the host's serial driver hold it (tens of kilobytes) while the client is busy. 4 kB
 * here dropped bytes mid-frame when a loaded test machine descheduled the reader for
 * a third of a second, a loss no real link has. */
#define TX_BUFFER 65536
#define RX_FIFO_BYTES 2 /* ATmega328P: UDR0's receive FIFO, besides the shift register */

typedef struct {
  int master;                       /* our end of the pty */
  uint8_t rx[LINE_BUFFER];          /* from the client, waiting to go on the line */
  size_t rx_len, rx_done;
  uint8_t tx[TX_BUFFER];            /* from the UART, waiting to reach the client */
  size_t tx_len;
  avr_uart_t *uart;                 /* simavr's UART0 */
  avr_irq_t *uart_input;
  avr_cycle_count_t next_byte_cycle; /* the line is busy with a byte until then */
  avr_cycle_count_t byte_cycles;    /* one byte on the line [cycles] */
  avr_cycle_count_t uart_byte_cycles; /* the byte time we gave simavr's UART [cycles] */
  uint64_t delivered, overrun, refused; /* bytes put on the line, by what became of them */
  avr_cycle_count_t next_loss_report;
} line_t;

static void on_uart_output(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  line_t *line = (line_t *)param;
  if (line->tx_len < TX_BUFFER) line->tx[line->tx_len++] = (uint8_t)value;
}

/* UART0 of the simulated MCU, by walking simavr's list of peripherals. */
static avr_uart_t *find_uart0(avr_t *avr) {
  for (avr_io_t *io = avr->io_port; io; io = io->next) {
    if (io->kind && strcmp(io->kind, "uart") == 0 && ((avr_uart_t *)io)->name == '0') {
      return (avr_uart_t *)io;
    }
  }
  return NULL;
}

/* Bytes in the receiver that the firmware has not read yet. */
static unsigned uart_unread(const avr_uart_t *uart) {
  return (unsigned)((uart->input.write + uart_fifo_fifo_size - uart->input.read) &
                    (uart_fifo_fifo_size - 1));
}

static void report_rx(const line_t *line, avr_cycle_count_t at, uint32_t frequency) {
  printf("RX %llu %llu %llu %llu\n", (unsigned long long)(at * 1000000ull / frequency),
         (unsigned long long)line->delivered, (unsigned long long)line->overrun,
         (unsigned long long)line->refused);
}

/* Puts the next byte on the line when it is due; returns 1 when the buffer ran empty. */
static int line_deliver(line_t *line, avr_t *avr, uint32_t frequency) {
  if (line->rx_done == line->rx_len || avr->cycle < line->next_byte_cycle) return 0;
  /* The line never idles while bytes wait: each starts where the last one ended. */
  if (line->next_byte_cycle + line->byte_cycles < avr->cycle) line->next_byte_cycle = avr->cycle;
  const avr_cycle_count_t starts = line->next_byte_cycle;
  line->next_byte_cycle += line->byte_cycles;
  const uint8_t byte = line->rx[line->rx_done++];
  avr_uart_t *uart = line->uart;
  int lost = 0;
  if (!avr_regbit_get(avr, uart->rxen)) {
    ++line->refused;
    lost = 1;
  } else if (uart_unread(uart) > RX_FIFO_BYTES) {
    /* The FIFO and the shift register are full as this byte's start bit comes: the chip
     * loses the byte in its shift register; losing this one instead counts the same. */
    ++line->overrun;
    lost = 1;
  } else {
    avr_raise_irq(line->uart_input, byte);
    ++line->delivered;
    if (byte == 0) report_rx(line, starts + line->byte_cycles, frequency);
  }
  if (lost && avr->cycle >= line->next_loss_report) { /* at most one report a millisecond */
    report_rx(line, avr->cycle, frequency);
    line->next_loss_report = avr->cycle + frequency / 1000;
  }
  return line->rx_done == line->rx_len;
}

/* simavr times a byte as 11 bits (a parity bit it always counts): give its UART the 8N1
 * byte time of the baud rate the firmware set, whenever the firmware sets one. */
static void correct_uart_byte_time(line_t *line) {
  avr_uart_t *uart = line->uart;
  if (uart->cycles_per_byte == line->uart_byte_cycles) return;
  line->uart_byte_cycles = uart->cycles_per_byte * 10 / 11;
  uart->cycles_per_byte = line->uart_byte_cycles;
}

/* Moves bytes between the pty and the UART; called after every instruction. */
static void line_service(line_t *line, avr_t *avr, int poll_pty, uint32_t frequency) {
  correct_uart_byte_time(line);
  const int ran_empty = line_deliver(line, avr, frequency);
  /* Refill as soon as the buffer runs empty, so a client that keeps writing keeps the
   * line busy; an idle line is polled every 250 us. */
  if ((poll_pty || ran_empty) && line->rx_done == line->rx_len) {
    ssize_t n = read(line->master, line->rx, sizeof line->rx);
    line->rx_len = n > 0 ? (size_t)n : 0;
    line->rx_done = 0;
  }
  if (poll_pty && line->tx_len > 0) {
    ssize_t n = write(line->master, line->tx, line->tx_len);
    if (n > 0) {
      memmove(line->tx, line->tx + n, line->tx_len - (size_t)n);
      line->tx_len -= (size_t)n;
    }
  }
}

int main(int argc, char **argv) {
  int fast = 0;
  const char *link_path = NULL;
  const char *elf_path = NULL;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--fast") == 0) {
      fast = 1;
    } else if (strcmp(argv[i], "--link") == 0 && i + 1 < argc) {
      link_path = argv[++i];
    } else if (argv[i][0] != '-' && !elf_path) {
      elf_path = argv[i];
    } else {
      fprintf(stderr, "usage: %s [--fast] [--link PATH] firmware.elf\n", argv[0]);
      return 2;
    }
  }
  if (!elf_path) {
    fprintf(stderr, "usage: %s [--fast] [--link PATH] firmware.elf\n", argv[0]);
    return 2;
  }

  /* simavr's loader and parts chat on stdout; keep stdout for this harness's own lines. */
  fflush(stdout);
  const int stdout_fd = dup(STDOUT_FILENO);
  dup2(STDERR_FILENO, STDOUT_FILENO);

  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(elf_path, &fw) != 0) {
    fprintf(stderr, "uno_harness: cannot read %s as an AVR ELF\n", elf_path);
    return 1;
  }
  long io_addr = find_symbol(elf_path, SIM_IO_SYMBOL);
  if (io_addr < 0) {
    fprintf(stderr, "uno_harness: %s has no symbol %s: build it with env uno_sim\n", elf_path,
            SIM_IO_SYMBOL);
    return 1;
  }
  if (!fw.mmcu[0]) strcpy(fw.mmcu, "atmega328p");
  if (!fw.frequency) fw.frequency = 16000000;
  avr_t *avr = avr_make_mcu_by_name(fw.mmcu);
  if (!avr) {
    fprintf(stderr, "uno_harness: simavr does not know the MCU %s\n", fw.mmcu);
    return 1;
  }
  avr_init(avr);
  avr_load_firmware(avr, &fw);

  /* UART0 goes to our line only, not also to simavr's stdout line printer. */
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);

  static line_t line;
  int slave = -1;
  char slavename[128];
  if (openpty(&line.master, &slave, slavename, NULL, NULL) < 0) {
    fprintf(stderr, "uno_harness: cannot create a pty: %s\n", strerror(errno));
    return 1;
  }
  struct termios tio;
  tcgetattr(line.master, &tio);
  cfmakeraw(&tio);
  tcsetattr(line.master, TCSANOW, &tio);
  fcntl(line.master, F_SETFL, fcntl(line.master, F_GETFL) | O_NONBLOCK);
  /* `slave` stays open: the master then never sees a hang-up when a client closes. */
  line.byte_cycles = fw.frequency * 10 / 115200;
  line.uart = find_uart0(avr);
  if (!line.uart) {
    fprintf(stderr, "uno_harness: %s has no UART0 in simavr\n", fw.mmcu);
    return 1;
  }
  line.uart_input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_uart_output, &line);
  if (link_path) {
    unlink(link_path);
    if (symlink(slavename, link_path) != 0) {
      fprintf(stderr, "uno_harness: cannot link %s: %s\n", link_path, strerror(errno));
    }
  }
  fflush(stdout);
  dup2(stdout_fd, STDOUT_FILENO);
  close(stdout_fd);
  setvbuf(stdout, NULL, _IOLBF, 0);
  printf("PTY %s\n", slavename);

  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);

  uint8_t last[SIM_IO_SIZE];
  memset(last, 0xAA, sizeof last);
  const double start = wall_s();
  const avr_cycle_count_t cycles_per_ms = fw.frequency / 1000;
  avr_cycle_count_t next_pace = 0;
  int state = cpu_Running;
  avr_cycle_count_t next_pty = 0;
  const avr_cycle_count_t pty_every = cycles_per_ms / 4; /* 250 us: < one 64-byte buffer */
  while (!g_stop && state != cpu_Done && state != cpu_Crashed) {
    state = avr_run(avr);
    const int poll_pty = avr->cycle >= next_pty;
    if (poll_pty) next_pty = avr->cycle + pty_every;
    line_service(&line, avr, poll_pty, fw.frequency);
    /* The outputs are looked at after every instruction, so every change is seen; never
     * half-way through a write, nor before the C runtime has copied the block's initial
     * contents (it copies .data byte by byte: magic first, version next). */
    const uint8_t *io = avr->data + io_addr;
    const int io_ready = memcmp(io, "FBIO", 4) == 0 && io[4] == SIM_IO_VERSION;
    if (!io_ready && avr->cycle > fw.frequency / 2) {
      fprintf(stderr, "uno_harness: %s has no floorbot_sim_io version %u after 0.5 s\n",
              elf_path, SIM_IO_VERSION);
      state = cpu_Crashed;
      break;
    }
    if (io_ready && io[SIM_IO_WRITING] == 0 &&
        memcmp(io + SIM_IO_SERVO, last + SIM_IO_SERVO, 9) != 0) {
      memcpy(last, io, SIM_IO_SIZE);
      const uint8_t *m = io + SIM_IO_MOTORS;
      printf("IO %llu %d %d %d %d %u\n",
             (unsigned long long)(avr->cycle * 1000000ull / fw.frequency), rd16(m),
             rd16(m + 2), rd16(m + 4), rd16(m + 6), io[SIM_IO_SERVO]);
    }
    if (!fast && avr->cycle >= next_pace) {
      next_pace = avr->cycle + cycles_per_ms / 10;
      const double ahead = (double)avr->cycle / fw.frequency - (wall_s() - start);
      if (ahead > 0.002) usleep((useconds_t)(ahead * 1e6));
    }
  }
  report_rx(&line, avr->cycle, fw.frequency);
  printf("END %d\n", state);
  fflush(stdout);
  close(slave);
  close(line.master);
  return state == cpu_Crashed ? 1 : 0;
}
