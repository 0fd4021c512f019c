#pragma once
/// The fuzz targets of dpslam's parsers of outside input. Each takes arbitrary bytes, feeds them
/// to the same code path `dpslam` uses, and checks what must hold whatever the input:
///  - the parser either returns, or throws dpslam::UserError with a one-line message that
///    names the file (or config origin); any other exception, a crash or a hang is a bug;
///  - what it returns is usable: finite numbers, consistent sizes, values in their ranges;
///  - where the program writes the parsed data back (TUM trajectories, effective configs), the
///    written text parses again to the same data.
/// A violated check prints the reason and aborts, so libFuzzer keeps the input.
///
/// The same functions run in the ordinary test suite over the seed corpora and over
/// tests/fuzz/regressions/<target>/ (every input a fuzzer or sanitizer found), see
/// FuzzRegressions_test.cpp, and under libFuzzer (libfuzzer_main.cpp, built by
/// -DDPSLAM_BUILD_FUZZERS=ON with clang). tests/fuzz/README.md says how to run them.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dpslam::fuzz {

using TargetFn = void (*)(const uint8_t* data, std::size_t size);

struct Target {
  const char* name;
  TargetFn fn;
};

/// carmen, dpslam_log, rawlog, detect, tum, relations, config, set, experiment.
const std::vector<Target>& targets();
/// The target named `name`, or nullptr.
const Target* findTarget(const std::string& name);

void carmen(const uint8_t* data, std::size_t size);
void dpslamLog(const uint8_t* data, std::size_t size);
void rawlog(const uint8_t* data, std::size_t size);
void detect(const uint8_t* data, std::size_t size);
void tum(const uint8_t* data, std::size_t size);
void relations(const uint8_t* data, std::size_t size);
void set(const uint8_t* data, std::size_t size);
void config(const uint8_t* data, std::size_t size);
void experiment(const uint8_t* data, std::size_t size);

}  // namespace dpslam::fuzz
