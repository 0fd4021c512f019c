// The libFuzzer entry point of one target: DPSLAM_FUZZ_TARGET names it (see CMakeLists.txt).

#include "tests/fuzz/FuzzTargets.h"

#include <cstdio>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const dpslam::fuzz::Target* target = [] {
    const dpslam::fuzz::Target* t = dpslam::fuzz::findTarget(DPSLAM_FUZZ_TARGET);
    if (!t) {
      std::fprintf(stderr, "unknown fuzz target %s\n", DPSLAM_FUZZ_TARGET);
      std::abort();
    }
    return t;
  }();
  target->fn(data, size);
  return 0;
}
