// The outbox: frames that wait for room in the UART's transmit buffer, so the main loop
// never waits for the line (docs/protocol.md §6, "Replies on a busy line"). An entry holds
// what a frame needs to be rendered, not the frame: the app encodes it when it fits.
#pragma once

#include <stdint.h>

#include "config.h"

namespace outbox {

// One frame to send: its type (protocol::Reply), its seq, and up to four bytes of body
// (the whole body of an ACK, NAK, CONFIG_VALUE or EVENT; STATUS_INFO and HELLO_INFO are
// rendered from the firmware's state when they are sent).
struct Entry {
  uint8_t type;
  uint8_t seq;
  uint8_t arg[4];
};

// A first-in first-out ring of config::kOutboxEntries entries.
class Outbox {
 public:
  Outbox() { reset(); }

  // Forgets every entry.
  void reset();

  // Appends an entry; false (and nothing changes) when the outbox is full.
  bool push(const Entry& entry);

  // The oldest entry; only when !empty().
  const Entry& front() const { return entries_[head_]; }

  // Removes the oldest entry; only when !empty().
  void pop();

  bool empty() const { return count_ == 0; }
  bool full() const { return count_ == config::kOutboxEntries; }
  uint8_t size() const { return count_; }

 private:
  Entry entries_[config::kOutboxEntries];
  uint8_t head_;   // index of the oldest entry
  uint8_t count_;  // entries held
};

}  // namespace outbox
