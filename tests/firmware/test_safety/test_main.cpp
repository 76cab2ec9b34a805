// Link watchdog timing with fake time, and the e-stop latch.
#include "../support/doctest_main.h"

#include "config.h"
#include "safety.h"

namespace {

// [us] the first age at which a 250 ms watchdog trips.
constexpr uint32_t kTripUs = 250000 - config::kWatchdogEarlyUs;

}  // namespace

TEST_CASE("no trip before the first frame (nothing to stop at boot)") {
  safety::Safety s;
  s.reset(0, 0);
  CHECK_FALSE(s.link_ok());
  CHECK_FALSE(s.link_expired(10000000, 250));
  CHECK(s.trips() == 0);
}

TEST_CASE("trips once the frame is WATCHDOG_MS old, less the early margin, once") {
  safety::Safety s;
  s.reset(0, 0);
  s.feed(100, 100000);
  CHECK(s.link_ok());
  CHECK_FALSE(s.link_expired(100000 + kTripUs - 1, 250));
  CHECK(s.link_expired(100000 + kTripUs, 250));
  CHECK_FALSE(s.link_ok());
  CHECK(s.watchdog_stopped());
  CHECK_FALSE(s.link_expired(100000 + kTripUs + 1000, 250));
  CHECK(s.trips() == 1);
}

TEST_CASE("a frame read after the pass began is not old") {
  safety::Safety s;
  s.reset(0, 0);
  s.feed(100, 100400);
  CHECK_FALSE(s.link_expired(100000, 250));  // the pass began 400 us before the read
}

TEST_CASE("every frame restarts the timeout") {
  safety::Safety s;
  s.reset(0, 0);
  for (uint32_t t = 0; t < 5000; t += 200) {
    s.feed(t, t * 1000);
    CHECK_FALSE(s.link_expired(t * 1000 + 199000, 250));
  }
  CHECK(s.trips() == 0);
}

TEST_CASE("link age saturates") {
  safety::Safety s;
  s.reset(0, 0);
  s.feed(10, 10000);
  CHECK(s.link_age_ms(110) == 100);
  CHECK(s.link_age_ms(100000) == 0xFFFF);
}

TEST_CASE("works across the 71-minute micros() wrap") {
  safety::Safety s;
  s.reset(0, 0);
  s.feed(4294967, 0xFFFE0000u);                              // 131 ms before the wrap
  CHECK_FALSE(s.link_expired(0xFFFE0000u + kTripUs - 1, 250));  // past the wrap
  CHECK(s.link_expired(0xFFFE0000u + kTripUs, 250));
}

TEST_CASE("e-stop latch") {
  safety::Safety s;
  s.latch_estop();
  CHECK(s.estop());
  s.clear_estop();
  CHECK_FALSE(s.estop());
}
