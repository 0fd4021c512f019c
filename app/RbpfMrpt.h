#pragma once
/// The whole of MRPT's RBPF options, through mrpt-slam: only the helper program `dpslam-rbpf`
/// (and the tests) link this, so that `dpslam` itself never loads mrpt-slam (app/Rbpf.h).

#include "app/Rbpf.h"

#include <mrpt/slam/CMetricMapBuilderRBPF.h>

#include <cstddef>
#include <string>

namespace dpslam {

/// MRPT's RBPF options from `ini_text` [section], through MRPT's own loader. Throws UserError
/// if the section is missing or MRPT rejects it (describeMrptRbpf's checks first, so the
/// errors are the ones `dpslam compare` gives before it runs anything), if a value is
/// malformed, or if [section] or a [section_*] holds a key that neither MRPT's RBPF nor its
/// rbpf-slam application reads (`names` names the keys in errors).
mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions loadMrptRbpfOptions(
    const std::string& ini_text, const std::string& section, const std::string& origin,
    const MrptKeyNames& names = {});

/// The number of particles and grid resolution MRPT will use with these options (0 if the
/// config has no occupancy grid).
std::size_t mrptParticleCount(const mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions& o);
double mrptGridResolution(const mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions& o);

}  // namespace dpslam
