#pragma once
/// Strict INI configuration, read with MRPT's config classes.
///
/// MRPT silently ignores a misspelled key; this wrapper does not: every key of the file must be
/// read by some part of the program (`requireAllKeysUsed`), every value must parse completely
/// and lie in its range, and every error names the file, section and key.

#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace mrpt::config {
class CConfigFileMemory;
}

namespace dpslam {

/// `text` as one printable line: control characters, NUL and bytes that are not UTF-8 shown
/// as \xNN, and text longer than kMaxMessageBytes cut, saying how long it was.
std::string printableMessage(const std::string& text);
constexpr std::size_t kMaxMessageBytes = 2000;

/// A user-facing error, printed as one line by main (exit code 1), naming the file (and line
/// or key) it is about. Input quoted in it cannot break the line or the terminal
/// (printableMessage).
struct UserError : std::runtime_error {
  explicit UserError(const std::string& what) : std::runtime_error(printableMessage(what)) {}
};

class Config {
 public:
  /// Loads `path`; throws UserError if it is not a regular file, is larger than 16 MiB or
  /// cannot be read.
  static Config fromFile(const std::string& path);
  /// Parses INI text; `origin` names it in errors. A key given twice in a section and a line
  /// longer than kMaxLineBytes are errors.
  static Config fromText(const std::string& text, const std::string& origin);

  Config(Config&&) noexcept;
  Config& operator=(Config&&) noexcept;
  ~Config();

  /// Applies an override "SECTION.key=value". Given on the command line (`from_set`), errors
  /// about the value name it as "--set SECTION.key=value"; otherwise they name the file.
  void applyOverride(const std::string& assignment, bool from_set = true);

  bool has(const std::string& section, const std::string& key) const;
  bool hasSection(const std::string& section) const;

  /// Typed getters. The default is used (and recorded in the effective config) when the key is
  /// absent. Values outside [min, max] or that do not parse are errors naming the key.
  double getDouble(const std::string& section, const std::string& key, double def,
                   double min = -1e300, double max = 1e300);
  long getInt(const std::string& section, const std::string& key, long def, long min = -(1L << 62),
              long max = (1L << 62));
  bool getBool(const std::string& section, const std::string& key, bool def);
  std::string getString(const std::string& section, const std::string& key, const std::string& def);
  /// A string that must be one of `choices`.
  std::string getChoice(const std::string& section, const std::string& key, const std::string& def,
                        const std::vector<std::string>& choices);
  /// A required key: an error if absent.
  std::string requireString(const std::string& section, const std::string& key);
  /// A whitespace- or comma-separated list of numbers.
  std::vector<double> getDoubleList(const std::string& section, const std::string& key,
                                    const std::vector<double>& def);

  /// Marks a whole section as consumed by another parser (e.g. MRPT's own options loaders).
  void markSectionUsed(const std::string& section);

  /// Throws UserError naming the first key of the file that no part of the program read.
  /// Only sections in `sections` are checked when it is non-empty.
  void requireAllKeysUsed(const std::vector<std::string>& sections = {}) const;

  /// The effective configuration as INI text: every value read, with defaults filled in.
  std::string effectiveIni() const;

  /// Raw text of a section, as "key = value" lines (for handing to MRPT loaders).
  std::string sectionText(const std::string& section) const;
  std::vector<std::string> sections() const;
  std::vector<std::string> keys(const std::string& section) const;

  const std::string& origin() const { return origin_; }
  /// "file [section] key" for error messages; for a value given with --set,
  /// "--set section.key=value [section] key".
  std::string where(const std::string& section, const std::string& key) const;

 private:
  Config();
  std::string raw(const std::string& section, const std::string& key) const;
  void record(const std::string& section, const std::string& key, const std::string& value);

  std::unique_ptr<mrpt::config::CConfigFileMemory> ini_;
  std::string origin_;
  std::map<std::string, std::map<std::string, std::string>> used_;
  std::set<std::string> used_sections_;
  /// (section, key) -> "--set ..." for the values applyOverride gave.
  std::map<std::pair<std::string, std::string>, std::string> overridden_;
};

}  // namespace dpslam
