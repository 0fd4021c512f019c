#include "app/StderrCapture.h"

#include <unistd.h>

#include <cstdio>

namespace dpslam {

StderrCapture::StderrCapture() {
  std::fflush(stderr);
  std::FILE* f = std::tmpfile();  // already unlinked; removed when closed
  if (!f) return;
  capture_fd_ = ::dup(::fileno(f));
  std::fclose(f);
  if (capture_fd_ < 0) return;
  saved_fd_ = ::dup(STDERR_FILENO);
  if (saved_fd_ < 0 || ::dup2(capture_fd_, STDERR_FILENO) < 0) {
    if (saved_fd_ >= 0) ::close(saved_fd_);
    ::close(capture_fd_);
    saved_fd_ = capture_fd_ = -1;
  }
}

StderrCapture::~StderrCapture() {
  restore();
}

void StderrCapture::restore() {
  if (capture_fd_ < 0) return;
  std::fflush(stderr);
  ::dup2(saved_fd_, STDERR_FILENO);
  ::close(saved_fd_);
  // Keep at most 4 KiB: only the first line is ever shown.
  char buf[4096];
  const ssize_t n = ::pread(capture_fd_, buf, sizeof buf, 0);
  if (n > 0) text_.assign(buf, static_cast<std::size_t>(n));
  ::close(capture_fd_);
  saved_fd_ = capture_fd_ = -1;
}

std::string StderrCapture::text() {
  restore();
  return text_;
}

std::string firstLine(const std::string& text) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    const auto b = line.find_first_not_of(" \t\r");
    if (b != std::string::npos) {
      const auto e = line.find_last_not_of(" \t\r");
      return line.substr(b, e - b + 1);
    }
    pos = end + 1;
  }
  return {};
}

}  // namespace dpslam
