#pragma once
/// MRPT's own options loaders, checked as strictly as dpslam's config: MRPT reads a value with
/// atoi/atof ("1e12" particles is 1, "abc" is 0, -3 becomes four billion in an unsigned field)
/// and never reports a key it did not read. MrptCheckedConfig stands between an INI text and
/// MRPT's loaders: it records every key they read and checks every value they are given, so a
/// misspelled key or a malformed value is a one-line error naming the key.

#include <mrpt/config/CConfigFileMemory.h>

#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace dpslam {

class MrptCheckedConfig final : public mrpt::config::CConfigFileBase {
 public:
  /// `origin` names the text in errors; `where` maps a (section, key) to a better name (e.g.
  /// "--set MappingApplication.sampleSize=-3 [MappingApplication] sampleSize") where known.
  MrptCheckedConfig(const std::string& ini_text, std::string origin,
                    std::map<std::pair<std::string, std::string>, std::string> where = {});

  /// Throws UserError naming the first key of `sections` that no loader has read, unless it is
  /// in `also_known` (keys other programs read, e.g. MRPT's rbpf-slam application's own) or is
  /// one of the keys MRPT's own stock INIs still carry but MRPT 2.5 no longer reads (e.g.
  /// KLD_binSize_PHI_deg, likelihoodMapSelection). A section none of whose keys was read is an
  /// error naming the section.
  /// Sections and keys compare case-insensitively, as MRPT's do.
  void requireAllKeysRead(const std::vector<std::string>& sections,
                          const std::set<std::string>& also_known) const;

  /// "ORIGIN [section] key", or the name given for it.
  std::string where(const std::string& section, const std::string& key) const;

  /// The first value error met in readString, if any. A bad value is not thrown through
  /// MRPT's loaders (they leak what they were building, and rethrow wrapped in a stack trace):
  /// readString gives MRPT the default and records the error, and the caller reports it once
  /// the loader has returned.
  const std::string& firstError() const { return error_; }

  void getAllSections(std::vector<std::string>& sections) const override;
  void getAllKeys(const std::string& section, std::vector<std::string>& keys) const override;
  void clear() override;

 protected:
  void writeString(const std::string& section, const std::string& name,
                   const std::string& str) override;
  /// Records the read and checks the value against the type its default tells (MRPT formats
  /// an int default with "%i", a double with "%.16e", a float with "%.10e", a bool as 0/1) and
  /// against the ranges MRPT's code assumes (kMrptRanges in the .cpp).
  std::string readString(const std::string& section, const std::string& name,
                         const std::string& defaultStr, bool failIfNotFound = false) const override;

 private:
  mrpt::config::CConfigFileMemory ini_;
  std::string origin_;
  std::map<std::pair<std::string, std::string>, std::string> where_;  ///< lower-cased keys
  mutable std::set<std::pair<std::string, std::string>> read_;        ///< lower-cased
  mutable std::string error_;
};

/// Keys of MRPT's stock rbpf-slam INIs that MRPT 2.5's loaders no longer read (lower case).
const std::set<std::string>& mrptLegacyKeys();

/// The keys of [MappingApplication] that MRPT's rbpf-slam application itself reads (its input,
/// output folder, logs and windows), not the RBPF: accepted and not used by `dpslam rbpf`
/// (lower case).
const std::set<std::string>& rbpfSlamAppKeys();

}  // namespace dpslam
