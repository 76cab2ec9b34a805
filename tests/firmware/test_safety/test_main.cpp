// Link watchdog timing with fake time, and the e-stop latch.
#include "../support/doctest_main.h"

#include "safety.h"

TEST_CASE("no trip before the first frame (nothing to stop at boot)") {
  safety::Safety s;
  s.reset(0);
  CHECK_FALSE(s.link_ok());
  CHECK_FALSE(s.link_expired(10000, 250));
  CHECK(s.trips() == 0);
}

TEST_CASE("trips exactly timeout_ms after the last valid frame, once") {
  safety::Safety s;
  s.reset(0);
  s.feed(100);
  CHECK(s.link_ok());
  CHECK_FALSE(s.link_expired(349, 250));
  CHECK(s.link_expired(350, 250));
  CHECK_FALSE(s.link_ok());
  CHECK(s.watchdog_stopped());
  CHECK_FALSE(s.link_expired(351, 250));
  CHECK(s.trips() == 1);
}

TEST_CASE("every frame restarts the timeout") {
  safety::Safety s;
  s.reset(0);
  for (uint32_t t = 0; t < 5000; t += 200) {
    s.feed(t);
    CHECK_FALSE(s.link_expired(t + 199, 250));
  }
  CHECK(s.trips() == 0);
}

TEST_CASE("link age saturates") {
  safety::Safety s;
  s.reset(0);
  s.feed(10);
  CHECK(s.link_age_ms(110) == 100);
  CHECK(s.link_age_ms(100000) == 0xFFFF);
}

TEST_CASE("works across the 49-day millis() wrap") {
  safety::Safety s;
  s.reset(0);
  s.feed(0xFFFFFF80u);                            // 128 ms before the wrap
  CHECK_FALSE(s.link_expired(0x00000070u, 250));  // 128 + 112 = 240 ms later
  CHECK(s.link_expired(0x0000007Au, 250));        // 128 + 122 = 250 ms later
}

TEST_CASE("e-stop latch") {
  safety::Safety s;
  s.latch_estop();
  CHECK(s.estop());
  s.clear_estop();
  CHECK_FALSE(s.estop());
}
