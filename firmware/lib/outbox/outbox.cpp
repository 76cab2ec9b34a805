#include "outbox.h"

namespace outbox {

namespace {

constexpr uint8_t kMask = config::kOutboxEntries - 1;

}  // namespace

void Outbox::reset() {
  head_ = 0;
  count_ = 0;
}

bool Outbox::push(const Entry& entry) {
  if (full()) return false;
  entries_[(head_ + count_) & kMask] = entry;
  ++count_;
  return true;
}

void Outbox::pop() {
  head_ = static_cast<uint8_t>((head_ + 1) & kMask);
  --count_;
}

}  // namespace outbox
