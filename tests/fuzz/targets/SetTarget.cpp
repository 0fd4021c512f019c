// Fuzz target of `--set SECTION.key=value` assignments, through the parser and validation that
// `dpslam run` uses: each line of the input is one --set, applied in order to a valid config.
// An error is one line naming the --set it came from (or the config, for a key it lacks); an
// accepted result's effective configuration must be accepted again.

#include "app/Config.h"
#include "app/RunSupport.h"
#include "tests/fuzz/FuzzSupport.h"
#include "tests/fuzz/FuzzTargets.h"

namespace dpslam::fuzz {
namespace {

const char* kOrigin = "/fuzz/base.ini";
const char* kBase =
    "[input]\nlog = track.rawlog\nsensor = sonar\n"
    "[filter]\nparticles = 5\nlikelihood_power = auto\n"
    "[sensor]\nmodel = sonar-cone\nresolution_m = 0.05\n";

}  // namespace

void set(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string effective;
  try {
    Config cfg = Config::fromText(kBase, kOrigin);
    std::size_t at = 0;
    while (at <= text.size()) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      const std::string line = text.substr(at, end - at);
      if (!line.empty()) cfg.applyOverride(line);
      at = end + 1;
    }
    RunSetup setup = validateRunConfig(cfg, kOrigin);
    check(setup.motion != nullptr, "set", "no motion model");
    effective = cfg.effectiveIni();
  } catch (const UserError& e) {
    const std::string m = e.what();
    check(m.rfind("--set ", 0) == 0 || m.rfind(kOrigin, 0) == 0, "set",
          "error message names neither a --set nor the config: " + m);
    check(m.find('\n') == std::string::npos, "set", "error message spans lines: " + m);
    return;
  }
  try {
    Config again = Config::fromText(effective, kOrigin);
    validateRunConfig(again, kOrigin);
  } catch (const UserError& e) {
    fail("set", std::string("the effective config of accepted --set values is rejected: ") +
                    e.what() + "\n--- input:\n" + text + "\n--- effective:\n" + effective);
  }
}

}  // namespace dpslam::fuzz
