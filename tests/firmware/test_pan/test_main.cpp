// Pan servo settling as a timeline.
#include "../support/doctest_main.h"

#include "pan.h"

TEST_CASE("settles settle_ms after a move, reported once") {
  pan::Pan p;
  p.reset(115, 0);
  p.command(170, 1000, 500);
  CHECK(p.angle_deg() == 170);
  CHECK_FALSE(p.settled());
  CHECK_FALSE(p.update(1499));
  CHECK_FALSE(p.settled());
  CHECK(p.update(1500));
  CHECK(p.settled());
  CHECK_FALSE(p.update(1501));
}

TEST_CASE("a new move before settling restarts the wait") {
  pan::Pan p;
  p.reset(115, 0);
  p.command(50, 0, 500);
  CHECK_FALSE(p.update(400));
  p.command(170, 400, 500);
  CHECK_FALSE(p.update(899));
  CHECK(p.update(900));
}

TEST_CASE("a move to the held, settled angle reports settled at once") {
  pan::Pan p;
  p.reset(115, 0);
  p.command(115, 10, 500);
  CHECK(p.settled());
  CHECK(p.update(10));
}

TEST_CASE("zero settle time settles on the next update") {
  pan::Pan p;
  p.reset(115, 0);
  p.command(90, 5, 0);
  CHECK(p.update(5));
}
