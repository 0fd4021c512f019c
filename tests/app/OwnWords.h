#pragma once
/// The check of an error that dpslam words itself where MRPT failed to read a file.

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace dpslam::test {

/// `message` is one line that starts with "PATH: ", contains every one of `parts`, and quotes
/// none of the wording of MRPT's exceptions and stack dumps.
inline void expectOwnOneLineError(const std::string& message, const std::string& path,
                                  const std::vector<std::string>& parts) {
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  for (const auto& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message;
  for (const char* mrpt :
       {"bug in", "deserialization method", "xception", "Original", "Call stack", "backtrace",
        "streaming header", "registered", "EOF", "Cannot read", "Assert",
        "Message:", "Location:", ".cpp", "CArchive", "====", "end-flag"})
    EXPECT_EQ(message.find(mrpt), std::string::npos)
        << "MRPT's wording '" << mrpt << "': " << message;
}

}  // namespace dpslam::test
