#pragma once
/// The strict parser of text inputs made of lines of blank-separated numbers: the trajectories
/// `dpslam eval` reads (TUM, MRPT's ground truth) and the benchmark's relations files.

#include <cstddef>
#include <string>
#include <vector>

namespace dpslam {

/// "ORIGIN:LINE: ", the prefix of an error about one line.
std::string lineWhere(const std::string& origin, std::size_t line_no);

/// The number of blank-separated (space, tab) columns of `line`; 0 for a blank line or a
/// comment ('#', or MRPT's '%', as first non-blank character).
std::size_t countColumns(const std::string& line);

/// Parses one data line into exactly `columns` finite numbers. Returns an empty vector for a
/// blank line or a comment (see countColumns). Throws UserError "ORIGIN:LINE: ..." naming the
/// problem (`what` describes the expected columns).
std::vector<double> parseNumberLine(const std::string& line, const std::string& origin,
                                    std::size_t line_no, std::size_t columns, const char* what);

/// Calls `fn(line, line_no)` for every line of `text` (1-based numbers, '\r' stripped).
template <class Fn>
void forEachLine(const std::string& text, Fn&& fn) {
  std::size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::size_t len = end - pos;
    if (len > 0 && text[pos + len - 1] == '\r') --len;
    fn(text.substr(pos, len), ++line_no);
    pos = end + 1;
  }
}

}  // namespace dpslam
