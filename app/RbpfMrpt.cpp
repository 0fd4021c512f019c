#include "app/RbpfMrpt.h"

#include "app/MrptConfigCheck.h"

namespace dpslam {

mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions loadMrptRbpfOptions(
    const std::string& ini_text, const std::string& section, const std::string& origin,
    const MrptKeyNames& names) {
  describeMrptRbpf(ini_text, section, origin, names);
  MrptCheckedConfig ini(ini_text, origin, names);
  mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions o;
  try {
    o.loadFromConfigFile(ini, section);
  } catch (const std::exception& e) {
    if (!ini.firstError().empty()) throw UserError(ini.firstError());
    throw UserError(origin + " [" + section +
                    "]: MRPT rejects the RBPF configuration: " + mrptErrorMessage(e));
  }
  if (!ini.firstError().empty()) throw UserError(ini.firstError());
  ini.read_int(section, "rawlog_offset", 0);  // checked by describeMrptRbpf
  std::vector<std::string> all, sections;
  ini.getAllSections(all);
  for (const auto& s : all)
    if (s == section || s.rfind(section + "_", 0) == 0) sections.push_back(s);
  ini.requireAllKeysRead(sections, rbpfSlamAppKeys());
  return o;
}

std::size_t mrptParticleCount(const mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions& o) {
  return o.PF_options.sampleSize;
}

double mrptGridResolution(const mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions& o) {
  return gridResolution(o.mapsInitializers);
}

}  // namespace dpslam
