#pragma once
/// What `dpslam batch` writes once its runs are done (or `--collect` merges run folders):
/// results.csv, and summary.md with a table and plots per dataset, the suite's summary, and
/// the runs that did not finish.

#include "app/Batch.h"

#include <string>
#include <vector>

namespace dpslam {

/// Writes OUT/results.csv, OUT/summary.md and OUT/plots/ from the rows.
void writeCollected(const std::string& out, const std::vector<ResultRow>& rows);

}  // namespace dpslam
