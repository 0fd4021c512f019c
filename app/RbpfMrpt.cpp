#include "app/RbpfMrpt.h"

#include "app/Rbpf.h"

#include <mrpt/config/CConfigFileMemory.h>

namespace dpslam {

mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions loadMrptRbpfOptions(
    const std::string& ini_text, const std::string& section, const std::string& origin) {
  describeMrptRbpf(ini_text, section, origin);
  mrpt::config::CConfigFileMemory ini(ini_text);
  mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions o;
  try {
    o.loadFromConfigFile(ini, section);
  } catch (const std::exception& e) {
    throw UserError(origin + " [" + section +
                    "]: MRPT rejects the RBPF configuration: " + mrptErrorMessage(e));
  }
  return o;
}

std::size_t mrptParticleCount(const mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions& o) {
  return o.PF_options.sampleSize;
}

double mrptGridResolution(const mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions& o) {
  return gridResolution(o.mapsInitializers);
}

}  // namespace dpslam
