#pragma once
/// The fields of a line of a text input (the text logs, TUM trajectories), read without
/// copies and numbers parsed exactly, independently of the locale.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace dpslam::logio {

/// Splits `line` at blanks (spaces, tabs) into `out` (views into `line`).
void splitFields(std::string_view line, std::vector<std::string_view>& out);
/// Parses the whole of `s` as a decimal number (locale-independent, exact as strtod).
/// Returns false if `s` is not entirely a number. NaN and inf parse (callers check).
bool parseNumber(std::string_view s, double& out);
/// "PATH:LINE: " prefix for errors.
std::string where(const std::string& path, std::size_t line);

}  // namespace dpslam::logio
