// Replies on a busy line, as timelines with fake time: nothing waits for transmit room, the
// input is read all the while, replies go out in order once they fit, and what cannot be
// kept is counted and reported (docs/protocol.md §6, "Replies on a busy line").
#include "../support/doctest_main.h"

#include "../support/rig.h"
#include "errors.h"
#include "outbox.h"

using namespace protocol;

namespace {

outbox::Entry entry(uint8_t seq) { return {kRepAck, seq, {kCmdPing, 0, 0, 0}}; }

// A firmware after its HELLO whose UART transmit ring fills as the Uno's does: the test
// plays the line with hw.transmit().
struct BusyRig : Rig {
  BusyRig() {
    take();
    hw.tx_fills = true;
    hw.tx_room = FakeHardware::kTxCapacity;
  }

  // Runs a pass every ms up to t_ms, the line sending 11.52 bytes a ms (115200 baud, 8N1)
  // each way: the firmware's replies out, and the bytes of incoming in.
  void drain_until(uint32_t t_ms, Bytes incoming = {}) {
    size_t next = 0;
    while (hw.now < t_ms) {
      line_milli_ += 11520;
      const unsigned n = line_milli_ / 1000;
      line_milli_ %= 1000;
      hw.transmit(n);
      for (unsigned i = 0; i < n && next < incoming.size(); ++i) hw.rx.push_back(incoming[next++]);
      at(hw.now + 1);
    }
  }

  // Sends bytes and runs passes at the current time until the firmware has read them all.
  void send_all(const Bytes& bytes) {
    hw.receive(bytes);
    while (!hw.rx.empty()) fw.poll();
  }

 private:
  uint32_t line_milli_ = 0;
};

Bytes frames(uint8_t first_seq, uint8_t count, uint8_t type, const Bytes& body = {}) {
  Bytes out;
  for (uint8_t i = 0; i < count; ++i) out = cat(out, frame(static_cast<uint8_t>(first_seq + i), type, body));
  return out;
}

}  // namespace

TEST_CASE("outbox: first in, first out across the wrap; a full outbox refuses") {
  outbox::Outbox box;
  CHECK(box.empty());
  for (uint8_t round = 0; round < 3; ++round) {
    for (uint8_t i = 0; i < config::kOutboxEntries; ++i) {
      CHECK(box.push(entry(static_cast<uint8_t>(round * 50 + i))));
    }
    CHECK(box.full());
    CHECK_FALSE(box.push(entry(99)));
    for (uint8_t i = 0; i < config::kOutboxEntries - 1; ++i) {
      CHECK(box.front().seq == round * 50 + i);
      box.pop();
    }
    REQUIRE(box.size() == 1);  // one left over, so the next round wraps
    box.pop();
    CHECK(box.empty());
  }
  box.push(entry(7));
  box.reset();
  CHECK(box.empty());
}

TEST_CASE("replies never wait for the transmit buffer, and go out in order once they fit") {
  BusyRig rig;
  rig.send_all(frames(1, 5, kCmdStatus));  // 5 x 40 bytes of STATUS_INFO: 200 > 63
  CHECK(rig.hw.blocking_writes == 0);
  rig.drain_until(30);  // 200 bytes take 17.4 ms of line
  CHECK(rig.hw.blocking_writes == 0);
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 5);
  for (uint8_t i = 0; i < 5; ++i) {
    CHECK(r[i].seq == i + 1);
    CHECK(r[i].type == kRepStatusInfo);
  }
}

TEST_CASE("input is read and executed while the line is stalled") {
  BusyRig rig;
  rig.hw.tx_room = 0;  // nothing can be sent at all
  Bytes batch = frames(1, 12, kCmdPing);
  batch = cat(batch, frame(13, kCmdConfigSet, cat({settings::kRampRate}, i16(5000))));
  batch = cat(batch, frame(14, kCmdDrive, cat(i16(77), i16(-77))));
  const uint32_t rx_before = rig.fw.counters().rx_bytes;
  rig.send_all(batch);
  CHECK(rig.fw.counters().rx_bytes - rx_before == batch.size());
  CHECK(rig.fw.settings().ramp_rate() == 5000);
  CHECK(rig.fw.drive().target_left() == 77);
  CHECK(rig.hw.blocking_writes == 0);
  CHECK(rig.take().empty());
  rig.at(20);
  CHECK(rig.hw.motor[2] == 77);  // the DRIVE acts though its ACK has not gone out
}

TEST_CASE("replies beyond the outbox are dropped, counted, and reported by an EVENT") {
  BusyRig rig;
  rig.hw.tx_room = 0;
  const uint8_t sent = config::kOutboxEntries + 4;
  rig.send_all(frames(1, sent, kCmdPing));
  CHECK(rig.fw.counters().replies_dropped == 4);
  rig.drain_until(100);
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == config::kOutboxEntries + 1u);
  for (uint8_t i = 0; i < config::kOutboxEntries; ++i) CHECK(acked({r[i]}, kCmdPing, i + 1));
  const Sent& report = r[config::kOutboxEntries];
  CHECK(report.type == kRepEvent);
  CHECK(report.body == Bytes({kEventRepliesDropped, 0, 4, 0}));
  CHECK(rig.hw.blocking_writes == 0);
  // Every command is accounted for: answered, or counted in a report.
  CHECK(config::kOutboxEntries + (report.body[2] | (report.body[3] << 8)) == sent);
}

TEST_CASE("on a saturated line the drop reports never crowd out the replies") {
  // PINGs back to back: 6-byte commands whose ACKs are 8 bytes, so a quarter of the ACKs
  // cannot go out however the firmware does it.
  BusyRig rig;
  rig.command(kCmdConfigSet, cat({settings::kWatchdogMs}, i16(2000)));
  rig.take();
  Bytes stream;
  for (int i = 0; i < 1000; ++i) stream = cat(stream, frame(static_cast<uint8_t>(i % 255 + 1), kCmdPing));
  rig.drain_until(1000, stream);  // 6000 bytes: 521 ms of line, then the replies drain
  CHECK(rig.fw.counters().rx_bytes >= stream.size());
  int acks = 0;
  int reported = 0;
  int reports = 0;
  for (const Sent& s : rig.take()) {
    if (s.type == kRepAck) ++acks;
    if (s.type == kRepEvent && s.body[0] == kEventRepliesDropped) {
      ++reports;
      reported += s.body[2] | (s.body[3] << 8);
    }
  }
  CHECK(acks + reported == 1000);     // every PING answered or counted
  CHECK(acks >= 700);                 // the line's worth: 521 ms x 11.52 B/ms / 8 B = 750
  CHECK(reports * 10 < acks);         // reports take about one frame in an outbox's worth
  CHECK(rig.hw.blocking_writes == 0);
}

TEST_CASE("telemetry that finds no room is skipped, and its seq is used up") {
  Rig rig;
  rig.take();
  rig.command(kCmdTelemetry, {20, 0});
  rig.hw.tx_room = 10;  // a 40-byte status block never fits
  rig.run_until(100);   // due at 20, 40, 60, 80, 100: five skipped
  CHECK(rig.take().empty());
  CHECK(rig.fw.counters().unsolicited_dropped == 5);
  rig.hw.tx_room = 64;
  rig.run_until(120);
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 1);
  CHECK(r[0].type == kRepTelemetry);
  CHECK(r[0].seq == 6);  // BOOT was 0; 1..5 were skipped: the companion counts the gap
}

TEST_CASE("an unsolicited frame never overtakes a reply that waits") {
  BusyRig rig;
  rig.command(kCmdConfigSet, cat({settings::kWatchdogMs}, i16(2000)));  // no LINK_LOST here
  rig.take();
  rig.hw.tx_room = 0;
  rig.send_all(frame(1, kCmdEstop));  // EVENT ESTOP_LATCHED, then the ACK
  rig.send_all(frame(2, kCmdLook, {kLookLeft}));
  rig.drain_until(600);  // PAN_SETTLED 500 ms after the LOOK
  const std::vector<Sent> r = rig.take();
  REQUIRE(r.size() == 4);
  CHECK(r[0].body == Bytes({kEventEstopLatched, 0, 0, 0}));
  CHECK(acked({r[1]}, kCmdEstop, 1));
  CHECK(acked({r[2]}, kCmdLook, 2));
  CHECK(r[3].body == Bytes({kEventPanSettled, 170, 0, 0}));
  CHECK(r[3].seq == r[0].seq + 1);
}
