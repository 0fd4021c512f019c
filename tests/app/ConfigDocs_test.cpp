// `dpslam run --help` says config/default.ini documents every key: for each way of running
// (both sensor models, both modes, scan matching, the three motion models), every key of the
// effective configuration appears in default.ini, set or in a commented "; key = value".

#include "app/Config.h"
#include "app/RunSupport.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <cctype>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

const std::string kDefaultIni = std::string(DPSLAM_SOURCE_DIR) + "/config/default.ini";

// "key =" at the start of a line or after "; " / ", " (a commented list of keys).
bool documents(const std::string& text, const std::string& key) {
  for (std::size_t at = text.find(key + " ="); at != std::string::npos;
       at = text.find(key + " =", at + 1)) {
    const char before = at == 0 ? '\n' : text[at - 1];
    if (before == '\n' || before == ' ') return true;
  }
  return false;
}

// The text with section `name`'s body replaced by `body`.
std::string withSection(const std::string& text, const std::string& name, const std::string& body) {
  const std::size_t start = text.find("[" + name + "]\n");
  const std::size_t end = text.find("\n[", start + 1);
  return text.substr(0, start) + "[" + name + "]\n" + body + text.substr(end);
}

TEST(ConfigDocs, DefaultIniDocumentsEveryKeyDpslamRunReads) {
  const std::string doc = dpslam::test::slurp(kDefaultIni);
  ASSERT_FALSE(doc.empty());
  struct Variant {
    std::string name, text;
    std::vector<std::string> overrides;
  };
  const std::vector<Variant> variants = {
      {"as shipped", doc, {}},
      {"hierarchical", doc, {"filter.mode=hierarchical"}},
      {"scan matching", doc, {"input.scan_matching=icp"}},
      {"mixture proposal", doc, {"input.scan_matching=mixture"}},
      {"thesis-binary", doc, {"sensor.model=thesis-binary"}},
      {"penetration", doc, {"sensor.model=penetration"}},
      {"virtual sonar", doc, {"input.virtual_sonar=9"}},
      {"mrpt_gaussian", withSection(doc, "motion", "model = mrpt_gaussian\n"), {}},
      {"thrun", withSection(doc, "motion", "model = thrun\n"), {}},
  };
  std::size_t keys = 0;
  for (const Variant& v : variants) {
    dpslam::Config cfg = dpslam::Config::fromText(v.text, kDefaultIni);
    for (const auto& o : v.overrides) cfg.applyOverride(o);
    ASSERT_NO_THROW(dpslam::validateRunConfig(cfg, kDefaultIni)) << v.name;
    std::istringstream eff(cfg.effectiveIni());
    std::string line, section;
    while (std::getline(eff, line)) {
      if (line.empty() || line[0] == ';' || line[0] == '#') continue;
      if (line[0] == '[') {
        section = line;
        continue;
      }
      const std::string key = line.substr(0, line.find_first_of(" ="));
      EXPECT_TRUE(documents(doc, key))
          << v.name << ": " << section << " " << key << " is not in config/default.ini";
      ++keys;
    }
  }
  EXPECT_GT(keys, 8 * 40u);  // each variant reads the whole run config
}

}  // namespace

namespace {

// config/laser.ini, the laser default: a valid run config whose every set key is one
// config/default.ini documents and carries its own comment on its line.
TEST(ConfigDocs, LaserIniSetsOnlyDocumentedKeysEachWithAComment) {
  const std::string laser_ini = std::string(DPSLAM_SOURCE_DIR) + "/config/laser.ini";
  const std::string text = dpslam::test::slurp(laser_ini);
  const std::string doc = dpslam::test::slurp(kDefaultIni);
  ASSERT_FALSE(text.empty());
  dpslam::Config cfg = dpslam::Config::fromText(text, laser_ini);
  ASSERT_NO_THROW(dpslam::validateRunConfig(cfg, laser_ini));
  std::istringstream in(text);
  std::string line, section;
  std::size_t keys = 0;
  while (std::getline(in, line)) {
    const std::size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos || line[first] == ';' || line[first] == '#') continue;
    if (line[0] == '[') {
      section = line;
      continue;
    }
    const std::string key = line.substr(0, line.find_first_of(" ="));
    EXPECT_TRUE(documents(doc, key)) << section << " " << key << " is not in config/default.ini";
    EXPECT_NE(line.find(';'), std::string::npos) << section << " " << key << " has no comment";
    ++keys;
  }
  EXPECT_GT(keys, 20u);
}

}  // namespace
