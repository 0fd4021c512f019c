#include "app/MrptConfigCheck.h"

#include "app/Config.h"
#include "app/Json.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <regex>

namespace dpslam {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// The value without a "//" comment (MRPT's rule: not after ':', as in a URL). MRPT's readers
/// leave a comment written without a blank before it ("0.10// ...") to atof, which ignores it.
std::string withoutComment(const std::string& s) {
  for (std::size_t pos = s.find("//"); pos != std::string::npos; pos = s.find("//", pos + 2))
    if (pos == 0 || s[pos - 1] != ':') return s.substr(0, pos);
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

enum class Kind { Integer, Real, Text };

/// The type of a key told by the default MRPT's read_* passes to readString.
Kind kindOfDefault(const std::string& def) {
  static const std::regex integer("-?[0-9]+");
  static const std::regex real("-?[0-9]\\.[0-9]+e[+-][0-9]+");
  if (std::regex_match(def, integer)) return Kind::Integer;
  if (std::regex_match(def, real)) return Kind::Real;
  return Kind::Text;
}

/// Bounds MRPT's RBPF assumes but does not check (keys of the main section, lower case). An
/// unsigned field read with read_int turns a negative value into billions.
struct Range {
  const char* key;
  double min, max;
};
constexpr Range kMrptRanges[] = {
    {"samplesize", 1, 1e7},
    {"pf_algorithm", 0, 3},
    {"resamplingmethod", 0, 3},
    {"adaptivesamplesize", 0, 1},
    {"beta", 0, 1},
    {"powfactor", 1e-300, 1e300},
    {"max_loglikelihood_dyn_range", 1e-300, 1e300},
    {"pfauxfilteroptimal_maximumsearchsamples", 1, 1e7},
    {"kld_maxsamplesize", 1, 1e7},
    {"kld_minsamplesize", 1, 1e7},
    {"kld_minsamplesperbin", 0, 1e7},
    {"kld_binsize_xy", 1e-300, 1e300},
    {"kld_binsize_phi_deg", 1e-300, 1e300},
    {"kld_delta", 1e-300, 1},
    {"kld_epsilon", 1e-300, 1e300},
    {"insertionlindistance", 0, 1e300},
    {"insertionangdistance_deg", 0, 1e300},
    {"localizelindistance", 0, 1e300},
    {"localizeangdistance_deg", 0, 1e300},
    {"resolution", 1e-6, 1e300},
};

/// Map counts ("occupancyGrid_count", ...) index sections with two digits.
constexpr double kMaxMapCount = 99;

}  // namespace

MrptCheckedConfig::MrptCheckedConfig(
    const std::string& ini_text, std::string origin,
    std::map<std::pair<std::string, std::string>, std::string> where)
    : ini_(ini_text), origin_(std::move(origin)) {
  for (auto& [k, v] : where) where_[{lower(k.first), lower(k.second)}] = std::move(v);
}

std::string MrptCheckedConfig::where(const std::string& section, const std::string& key) const {
  const auto it = where_.find({lower(section), lower(key)});
  if (it != where_.end()) return it->second;
  return origin_ + " [" + section + "] " + key;
}

void MrptCheckedConfig::getAllSections(std::vector<std::string>& sections) const {
  ini_.getAllSections(sections);
}

void MrptCheckedConfig::getAllKeys(const std::string& section,
                                   std::vector<std::string>& keys) const {
  ini_.getAllKeys(section, keys);
}

void MrptCheckedConfig::clear() {
  ini_.clear();
}

void MrptCheckedConfig::writeString(const std::string& section, const std::string& name,
                                    const std::string& str) {
  ini_.write(section, name, str);
}

std::string MrptCheckedConfig::readString(const std::string& section, const std::string& name,
                                          const std::string& defaultStr,
                                          bool failIfNotFound) const {
  read_.insert({lower(section), lower(name)});
  // Absent: MRPT's own answer (the default, or its "key not found" exception).
  if (!ini_.keyExists(section, name))
    return ini_.read_string(section, name, defaultStr, failIfNotFound);
  const std::string value = trim(withoutComment(ini_.read_string(section, name, defaultStr)));
  // A bad value is recorded and MRPT is given the default, so that no exception goes through
  // MRPT's loaders (they leak what they were building); the caller reports firstError().
  const auto bad = [&](const std::string& why) {
    if (error_.empty()) error_ = where(section, name) + ": '" + value + "' " + why;
    return defaultStr;
  };
  const Kind kind = kindOfDefault(defaultStr);
  double v = 0;
  if (kind == Kind::Integer) {
    const std::string l = lower(value);
    // read_bool passes "0"/"1" and also takes these words.
    if ((defaultStr == "0" || defaultStr == "1") &&
        (l == "true" || l == "false" || l == "yes" || l == "no"))
      return value;
    char* end = nullptr;
    errno = 0;
    const long long n = std::strtoll(value.c_str(), &end, 10);
    if (value.empty() || end != value.c_str() + value.size()) return bad("is not an integer");
    if (errno == ERANGE || n < INT_MIN || n > INT_MAX) return bad("is out of the integer range");
    v = static_cast<double>(n);
  } else if (kind == Kind::Real) {
    char* end = nullptr;
    errno = 0;
    v = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size()) return bad("is not a number");
    if (!std::isfinite(v) || errno == ERANGE) return bad("is not a finite number");
  } else {
    // An enum (PF_algorithm, resamplingMethod) is read by name or number: a number is ranged.
    char* end = nullptr;
    v = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size()) return value;
  }
  const std::string key = lower(name);
  const auto range = std::find_if(std::begin(kMrptRanges), std::end(kMrptRanges),
                                  [&](const Range& r) { return key == r.key; });
  double min = -1e300, max = 1e300;
  if (range != std::end(kMrptRanges)) {
    min = range->min;
    max = range->max;
  } else if (key.size() > 6 && key.compare(key.size() - 6, 6, "_count") == 0) {
    min = 0;
    max = kMaxMapCount;
  }
  if (!(v >= min)) return bad("must be >= " + Json::number(min));
  if (!(v <= max)) return bad("must be <= " + Json::number(max));
  return value;
}

void MrptCheckedConfig::requireAllKeysRead(const std::vector<std::string>& sections,
                                           const std::set<std::string>& also_known) const {
  for (const auto& s : sections) {
    std::vector<std::string> keys;
    ini_.getAllKeys(s, keys);
    const bool any_read = std::any_of(keys.begin(), keys.end(), [&](const std::string& k) {
      return read_.count({lower(s), lower(k)}) > 0;
    });
    if (!keys.empty() && !any_read && s.find('_') != std::string::npos)
      throw UserError(origin_ + " [" + s +
                      "]: MRPT's RBPF-SLAM reads nothing of this section (a misspelled name, or "
                      "a map beyond the count its *_count key gives)");
    for (const auto& k : keys) {
      if (read_.count({lower(s), lower(k)}) || also_known.count(lower(k)) ||
          mrptLegacyKeys().count(lower(k)))
        continue;
      throw UserError(where(s, k) +
                      ": unknown key (MRPT's RBPF-SLAM reads no such key in this section)");
    }
  }
}

const std::set<std::string>& mrptLegacyKeys() {
  // In MRPT's own rbpf-slam INIs (/usr/share/mrpt/config_files/rbpf-slam), read by older MRPT
  // versions and by none of 2.5's loaders (which read e.g. KLD_binSize_PHI in radians instead):
  // accepted, as MRPT accepts them, without effect.
  static const std::set<std::string> keys = {
      "kld_binsize_phi_deg",          "likelihoodmapselection",     "enableinsertion_pointsmap",
      "enableinsertion_landmarksmap", "enableinsertion_gridmaps",   "enableinsertion_gasgridmaps",
      "enableinsertion_beaconmap",    "onlyclosestcorrespondences", "minlaserscannoisestd",
      "disablesaveas3dobject"};
  return keys;
}

const std::set<std::string>& rbpfSlamAppKeys() {
  // apps/rbpf-slam (mrpt::apps::RBPF_SLAM_App_Base::initialize), lower case.
  static const std::set<std::string> keys = {"rawlog_file",
                                             "rawlog_offset",
                                             "logoutput_dir",
                                             "log_frequency",
                                             "generate_log_joint_h",
                                             "generate_log_info",
                                             "save_pose_log",
                                             "save_map_images",
                                             "save_3d_scene",
                                             "save_enose_readings",
                                             "camera_3dscene_follows_robot",
                                             "show_progress_in_window",
                                             "show_progress_in_window_delay_ms",
                                             "metric_map_continuation_gridmap_file",
                                             "simplemap_continuation",
                                             "metric_map_continuation_start_pose_x",
                                             "metric_map_continuation_start_pose_y",
                                             "metric_map_continuation_start_pose_phi_deg",
                                             "progress_window_width",
                                             "progress_window_height"};
  return keys;
}

}  // namespace dpslam
