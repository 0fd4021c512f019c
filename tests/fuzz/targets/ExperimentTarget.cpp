// Fuzz target of `dpslam batch` experiment files: loadExperiment (every check `dpslam batch`
// makes before running anything), then the expansion into runs. An accepted experiment must
// expand into exactly experimentRunCount runs (at most kMaxBatchRuns), with unique,
// filesystem-safe ids, each run's overrides ending with its seed and thread settings.

#include "app/Batch.h"
#include "tests/fuzz/FuzzSupport.h"
#include "tests/fuzz/FuzzTargets.h"

#include <cctype>
#include <set>

namespace dpslam::fuzz {

void experiment(const uint8_t* data, std::size_t size) {
  const std::string& path = inputAsFile(data, size);
  Experiment e;
  try {
    e = loadExperiment(path);
  } catch (const UserError& err) {
    checkUserError("experiment", err, path);
    return;
  }
  check(!e.datasets.empty() && !e.methods.empty() && !e.seeds.empty(), "experiment",
        "accepted an experiment without datasets, methods or seeds");
  const double count = experimentRunCount(e);
  check(count >= 1 && count <= static_cast<double>(kMaxBatchRuns), "experiment",
        "accepted an experiment with a run count outside [1, kMaxBatchRuns]");
  // Expanding and checking ~10^5 runs takes over 10 s under the sanitizers (a libFuzzer
  // timeout, not a product problem: `dpslam batch --list` lists them in 0.3 s); large
  // expansions are the same product of value lists as small ones, so only the count is checked.
  // 5,000 was still too many: a 2,187-run expansion took 8 s under ASan with libFuzzer's leak
  // check at nice 19 on a loaded machine (regressions/experiment/seven-sweeps-slow-to-expand).
  constexpr double kMaxExpandedRuns = 500;
  if (count > kMaxExpandedRuns) return;
  std::vector<BatchRun> runs;
  try {
    runs = expandRuns(e);
  } catch (const UserError& err) {
    checkUserError("experiment", err, e.path);
    return;
  }
  check(static_cast<double>(runs.size()) == count, "experiment",
        "expandRuns gave another number of runs than experimentRunCount");
  std::set<std::string> ids;
  for (const BatchRun& r : runs) {
    check(!r.id.empty() && ids.insert(r.id).second, "experiment", "empty or repeated run id");
    for (const char c : r.id)
      check(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ||
                c == '=',
            "experiment", "run id with a character unsafe in a file name");
    check(r.id != "." && r.id != "..", "experiment", "run id '.' or '..'");
    check(r.params.size() == e.params.size(), "experiment", "a run lacks a parameter");
    check(r.overrides.size() >= 3 && r.overrides.back() == "filter.threads=1" &&
              r.overrides[r.overrides.size() - 3] == "filter.seed=" + r.seed,
          "experiment", "a run's overrides do not end with its seed and threads");
  }
}

}  // namespace dpslam::fuzz
