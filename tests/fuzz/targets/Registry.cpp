#include "tests/fuzz/FuzzTargets.h"

namespace dpslam::fuzz {

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {{"carmen", carmen},
                                        {"dpslam_log", dpslamLog},
                                        {"rawlog", rawlog},
                                        {"detect", detect},
                                        {"tum", tum},
                                        {"relations", relations},
                                        {"config", config},
                                        {"set", set},
                                        {"experiment", experiment}};
  return t;
}

const Target* findTarget(const std::string& name) {
  for (const Target& t : targets())
    if (name == t.name) return &t;
  return nullptr;
}

}  // namespace dpslam::fuzz
