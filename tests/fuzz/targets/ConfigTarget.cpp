// Fuzz target of INI configs, through the validation `dpslam run` uses (validateRunConfig).
// A config it accepts must be runnable, and its effective configuration (written as
// config.ini beside every result) must be accepted again and give the same settings.

#include "app/Config.h"
#include "app/RunSupport.h"
#include "tests/fuzz/FuzzSupport.h"
#include "tests/fuzz/FuzzTargets.h"

#include <cmath>

namespace dpslam::fuzz {
namespace {

const char* kOrigin = "/fuzz/config.ini";

bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

}  // namespace

void config(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string effective;
  RunSettings first;
  try {
    Config cfg = Config::fromText(text, kOrigin);
    RunSetup setup = validateRunConfig(cfg, kOrigin);
    check(setup.motion != nullptr, "config", "no motion model");
    first = setup.settings;
    effective = cfg.effectiveIni();
  } catch (const UserError& e) {
    checkUserError("config", e, kOrigin);
    return;
  }
  // config.ini must be a config that reproduces the run.
  try {
    Config again = Config::fromText(effective, kOrigin);
    RunSetup setup = validateRunConfig(again, kOrigin);
    const RunSettings& s = setup.settings;
    check(s.log_path == first.log_path, "config", "effective config changes [input] log");
    check(s.format == first.format && s.sensor == first.sensor &&
              s.sensor_model == first.sensor_model && s.progress == first.progress,
          "config", "effective config changes a choice");
    check(s.max_steps == first.max_steps && s.seed == first.seed &&
              s.filter.particles == first.filter.particles &&
              s.filter.proposals_per_particle == first.filter.proposals_per_particle &&
              s.filter.threads == first.filter.threads,
          "config", "effective config changes an integer");
    check(same(s.sensor_opts.resolution_m, first.sensor_opts.resolution_m) &&
              same(s.filter.resample_ess_fraction, first.filter.resample_ess_fraction) &&
              same(s.laser_max_range_m, first.laser_max_range_m) &&
              same(s.limits.max_range_m, first.limits.max_range_m) &&
              same(s.initial_pose.x_m, first.initial_pose.x_m) &&
              same(s.initial_pose.theta_rad, first.initial_pose.theta_rad),
          "config", "effective config changes a number");
    check(s.out_dir == first.out_dir, "config", "effective config changes [output] dir");
  } catch (const UserError& e) {
    fail("config", std::string("the effective config of an accepted config is rejected: ") +
                       e.what() + "\n--- input:\n" + text + "\n--- effective:\n" + effective);
  }
}

}  // namespace dpslam::fuzz
