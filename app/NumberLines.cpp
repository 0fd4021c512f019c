#include "app/NumberLines.h"

#include "app/Config.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace dpslam {

namespace {

std::vector<std::string> splitTokens(const std::string& line) {
  std::vector<std::string> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    tokens.push_back(line.substr(b, i - b));
  }
  // '#' (TUM, dpslam) and '%' (MRPT's text matrices) start comments.
  if (!tokens.empty() && (tokens[0][0] == '#' || tokens[0][0] == '%')) tokens.clear();
  return tokens;
}

}  // namespace

std::string lineWhere(const std::string& origin, std::size_t line_no) {
  return origin + ":" + std::to_string(line_no) + ": ";
}

std::size_t countColumns(const std::string& line) {
  return splitTokens(line).size();
}

std::vector<double> parseNumberLine(const std::string& line, const std::string& origin,
                                    std::size_t line_no, std::size_t columns, const char* what) {
  const auto where = [&] { return lineWhere(origin, line_no); };
  const std::vector<std::string> tokens = splitTokens(line);
  if (tokens.empty()) return {};
  if (tokens.size() != columns)
    throw UserError(where() + "expected " + std::to_string(columns) + " columns (" + what +
                    "), got " + std::to_string(tokens.size()));
  std::vector<double> values;
  values.reserve(columns);
  for (std::size_t c = 0; c < tokens.size(); ++c) {
    const char* s = tokens[c].c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s, &end);
    // A token with a NUL byte inside: strtod stops there, the rest must not be ignored.
    if (end == s || end != s + tokens[c].size())
      throw UserError(where() + "column " + std::to_string(c + 1) + " '" + tokens[c] +
                      "' is not a number");
    if (!std::isfinite(v) || errno == ERANGE)
      throw UserError(where() + "column " + std::to_string(c + 1) + " '" + tokens[c] +
                      "' is not a finite number");
    values.push_back(v);
  }
  return values;
}

}  // namespace dpslam
