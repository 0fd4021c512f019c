#include "app/SimplemapWriter.h"

#include "app/GzOutput.h"
#include "app/MrptObservations.h"

#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/poses/CPose3DPDFGaussian.h>
#include <mrpt/serialization/CArchive.h>

#include <cstdint>
#include <stdexcept>

namespace dpslam {
namespace {

/// A CSimpleMap that serialises keyframes as they are made instead of holding them: the bytes
/// are CSimpleMap's own (same class name, same version, the same count and pairs as its
/// serializeTo writes), so MRPT reads the file as the CSimpleMap it is.
class StreamedSimplemap final : public mrpt::maps::CSimpleMap {
 public:
  StreamedSimplemap(const Log& log, const std::vector<StampedPose>& poses, bool with_sonar)
      : log_(log), poses_(poses), with_sonar_(with_sonar) {
    while (keyframes_ < log.steps.size() && log.sourceStep(keyframes_) < poses.size()) ++keyframes_;
  }

 protected:
  void serializeTo(mrpt::serialization::CArchive& out) const override {
    out.WriteAs<uint32_t>(keyframes_);
    mrpt::math::CMatrixDouble66 cov;
    cov.setZero();
    const double sd[6] = {kSimplemapSigmaXy_m,    kSimplemapSigmaXy_m,     kSimplemapSigmaOffPlane,
                          kSimplemapSigmaYaw_rad, kSimplemapSigmaOffPlane, kSimplemapSigmaOffPlane};
    for (int i = 0; i < 6; ++i) cov(i, i) = sd[i] * sd[i];
    for (std::size_t k = 0; k < keyframes_; ++k) {
      const LogStep& step = log_.steps[k];
      const StampedPose& p = poses_[log_.sourceStep(k)];
      if (p.t_s != step.timestamp_s)
        throw std::logic_error("simplemap: the pose of step " + std::to_string(log_.sourceStep(k)) +
                               " is not at its scan's time");
      const mrpt::poses::CPose3DPDFGaussian pdf(
          mrpt::poses::CPose3D(p.pose.x_m, p.pose.y_m, 0, p.pose.theta_rad, 0, 0), cov);
      out << pdf << simplemapFrame(step, with_sonar_);
    }
  }

 private:
  const Log& log_;
  const std::vector<StampedPose>& poses_;
  bool with_sonar_;
  std::size_t keyframes_ = 0;
};

}  // namespace

mrpt::obs::CSensoryFrame simplemapFrame(const LogStep& step, bool with_sonar) {
  mrpt::obs::CSensoryFrame sf;
  if (step.has_laser && !step.laser.ranges_m.empty())
    sf.insert(toMrptLaserScan(step.laser, step.timestamp_s));
  if (with_sonar && step.has_sonar && !step.sonar.beams.empty())
    sf.insert(toMrptSonarRing(step.sonar, step.timestamp_s));
  return sf;
}

void writeSimplemap(const std::string& path, const Log& log, const std::vector<StampedPose>& poses,
                    bool with_sonar) {
  const StreamedSimplemap map(log, poses, with_sonar);
  // Level 1, as MRPT's CFileGZOutputStream (CSimpleMap::saveToFile) writes it.
  writeMrptGz(
      path, "simplemap", [&](mrpt::serialization::CArchive& arch) { arch << map; }, 1);
}

}  // namespace dpslam
