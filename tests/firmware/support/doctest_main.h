// The main() every native test suite shares. PlatformIO's doctest runner reads the
// per-assertion "success" lines; "no-exitcode" leaves the verdict to that parser.
#pragma once

#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest.h>

int main(int argc, char** argv) {
  doctest::Context context;
  context.setOption("success", true);
  context.setOption("no-exitcode", true);
  context.applyCommandLine(argc, argv);
  return context.run();
}
