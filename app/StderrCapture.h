#pragma once
/// Catches what third-party code prints on stderr (file descriptor 2) while it runs: libpng
/// writes "libpng error: ..." itself before OpenCV returns an empty image, and OpenCV adds its
/// own warning line; a user should see one error naming the file instead.

#include <string>

namespace dpslam {

/// While alive, file descriptor 2 goes to an anonymous temporary file; text() restores stderr
/// and returns what was written meanwhile. Process-wide: every thread's stderr is caught, so
/// hold it only around a short single call. If stderr cannot be redirected nothing is caught.
class StderrCapture {
 public:
  StderrCapture();
  ~StderrCapture();
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

  /// Restores stderr (once) and returns the caught text.
  std::string text();

 private:
  void restore();
  int saved_fd_ = -1;    ///< the original stderr while redirected
  int capture_fd_ = -1;  ///< the temporary file
  std::string text_;
};

/// The first non-empty line of `text` without surrounding blanks ("" if none).
std::string firstLine(const std::string& text);

}  // namespace dpslam
