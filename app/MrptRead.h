#pragma once
/// Reading MRPT serialised objects (rawlogs, gridmaps) from an InputFile, and what MRPT's
/// deserialiser says when it cannot, in this program's words.

#include "app/FileUtil.h"

#include <mrpt/io/CStream.h>

#include <cstdint>
#include <exception>
#include <string>

namespace dpslam {

/// mrpt::io::CStream over an InputFile, so MRPT deserialises straight from the (possibly
/// gzipped) file. A zlib error is kept here and reported as a short read, which MRPT turns
/// into an exception; the reader then reports the kept message (which names the file) instead
/// of MRPT's.
class InputFileStream : public mrpt::io::CStream {
 public:
  explicit InputFileStream(InputFile& f) : f_(f) {}
  size_t Read(void* buf, size_t n) override;
  size_t Write(const void*, size_t) override { return 0; }
  uint64_t Seek(int64_t, CStream::TSeekOrigin) override { return f_.position(); }
  uint64_t getTotalBytesCount() const override { return 0; }
  uint64_t getPosition() const override { return f_.position(); }
  std::string getStreamDescription() const override { return f_.path(); }
  /// The InputFile's error ("PATH: ...") if a read failed, else "".
  const std::string& error() const { return error_; }

 private:
  InputFile& f_;
  std::string error_;
};

/// What an exception of MRPT's deserialiser says about the bytes, in this program's words: MRPT's
/// texts span many lines (nested "Exception while parsing typed object 'X'", "Original
/// exception:", call stack backtraces) and speak of its internals ("bug in deserialization",
/// "streaming header"). Only the classes being parsed (named by the file) are kept from them.
struct MrptReadError {
  enum class Kind {
    kTruncated,     ///< a short read: the object goes on past the end of the data
    kNotAnObject,   ///< no MRPT object header where one must start
    kUnknownClass,  ///< a class MRPT does not know
    kBadVersion,    ///< a format version the class does not have
    kBadEnd,        ///< the object's data does not end where it should
    kTooLarge,      ///< a length field asks for more memory than can be allocated
    kCorrupt,       ///< anything else the object's own reader refused
  };
  Kind kind = Kind::kCorrupt;
  std::string classes;     ///< "CSensoryFrame > CObservation2DRangeScan" (outermost first)
  std::string class_name;  ///< the unknown class (kUnknownClass)
  std::string version;     ///< the unknown version number (kBadVersion)

  /// ", while reading A > B" (the classes being read), or "".
  std::string reading() const;
  /// One line saying what is wrong; `file_kind` ("rawlog", "gridmap") names the kind of file
  /// that was expected ("truncated rawlog", "not an MRPT gridmap").
  std::string describe(const std::string& file_kind) const;
};

/// Classifies an exception thrown by MRPT while deserialising; `eof`: the data was exhausted
/// (a CExceptionEOF, or the input is at its end), which makes it a truncation.
MrptReadError classifyMrptReadError(const std::exception& ex, bool eof);

}  // namespace dpslam
