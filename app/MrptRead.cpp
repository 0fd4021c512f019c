#include "app/MrptRead.h"

#include "app/Config.h"

#include <new>
#include <stdexcept>
#include <vector>

namespace dpslam {

size_t InputFileStream::Read(void* buf, size_t n) {
  try {
    return f_.read(buf, n);
  } catch (const UserError& e) {
    error_ = e.what();
    return 0;
  }
}

std::string MrptReadError::reading() const {
  return classes.empty() ? "" : ", while reading " + classes;
}

std::string MrptReadError::describe(const std::string& file_kind) const {
  switch (kind) {
    case Kind::kTruncated:
      return "the data ends in the middle of the object (truncated " + file_kind + ")" + reading();
    case Kind::kNotAnObject:
      if (classes.empty())
        return "no MRPT object starts there (corrupt, or not an MRPT " + file_kind + ")";
      return "no valid object header (corrupt data)" + reading();
    case Kind::kUnknownClass:
      return "unknown class '" + class_name +
             "' (a corrupt class name, or a class of a newer MRPT)" + reading();
    case Kind::kBadVersion:
      return "unknown format version " + version + " (corrupt, or written by a newer MRPT)" +
             reading();
    case Kind::kBadEnd:
      return "the object does not end where its format says (corrupt data)" + reading();
    case Kind::kTooLarge:
      return "an object claims more memory than its data could need (a corrupt length "
             "field?)" +
             reading();
    case Kind::kCorrupt:
      break;
  }
  return "a value its class refuses (corrupt data)" + reading();
}

namespace {

/// The text between the two `quote`s that follow `key` in `text` ("" if absent).
std::string quotedAfter(const std::string& text, const std::string& key, char quote = '\'') {
  const auto k = text.find(key);
  if (k == std::string::npos) return "";
  const auto b = text.find(quote, k + key.size());
  if (b == std::string::npos) return "";
  const auto e = text.find(quote, b + 1);
  return e == std::string::npos ? "" : text.substr(b + 1, e - b - 1);
}

}  // namespace

MrptReadError classifyMrptReadError(const std::exception& ex, bool eof) {
  const std::string what = ex.what();
  MrptReadError r;
  // The classes being parsed, outermost first (MRPT names the stream after them: "from PATH").
  const std::string typed = "Exception while parsing typed object '";
  std::vector<std::string> chain;
  for (auto at = what.find(typed); at != std::string::npos; at = what.find(typed, at + 1)) {
    const auto b = at + typed.size();
    const auto e = what.find('\'', b);
    if (e == std::string::npos) break;
    const std::string cls = what.substr(b, e - b);
    if (!cls.empty() && cls.size() <= 120 && cls.find('/') == std::string::npos &&
        (chain.empty() || chain.back() != cls))
      chain.push_back(cls);
  }
  for (const auto& c : chain) r.classes += (r.classes.empty() ? "" : " > ") + c;
  using K = MrptReadError::Kind;
  const auto has = [&](const char* s) { return what.find(s) != std::string::npos; };
  if (eof) {
    r.kind = K::kTruncated;
  } else if (dynamic_cast<const std::bad_alloc*>(&ex) ||
             dynamic_cast<const std::length_error*>(&ex) || has("bad_alloc") ||
             has("bad_array_new_length") || has("vector::") || has("basic_string::")) {
    r.kind = K::kTooLarge;
  } else if (has("which is not registered")) {
    r.kind = K::kUnknownClass;
    r.class_name = quotedAfter(what, "Stored object has class");
  } else if (has("unknown serialization version")) {
    r.kind = K::kBadVersion;
    r.version = quotedAfter(what, "unknown serialization version number:");
  } else if (has("end-flag missing")) {
    r.kind = K::kBadEnd;
  } else if (has("(EOF?)") || has("due to EOF")) {
    r.kind = K::kTruncated;
  } else if (has("streaming header") || has("Class name has more than") ||
             has("Cannot read object class name") || has("Stored class does not match")) {
    r.kind = K::kNotAnObject;
  }
  return r;
}

}  // namespace dpslam
