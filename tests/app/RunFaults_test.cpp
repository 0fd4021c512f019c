// Faults and limits of `dpslam run`, on the real binary: a signal mid-run, an unwritable or full
// output folder, absurd inputs (billion-metre ranges, teleports, maps and filters larger than
// memory). In every case: a clear one-line error or a clean stop, exit != 0, and no file under
// a final name that is partial; what was completed is kept and marked "completed": false.

#include "app/TrajectoryIO.h"
#include "tests/app/TestFiles.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;
const std::string kDefault = kSource + "/config/default.ini";

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_faults_", name);
}

using dpslam::test::slurp;

struct SpawnOptions {
  long file_size_limit = -1;  ///< RLIMIT_FSIZE in bytes (-1: unchanged); SIGXFSZ is ignored
};

/// Starts `dpslam run ARGS` with stderr to `err`. Returns the child's pid.
pid_t spawnRun(const std::vector<std::string>& args, const fs::path& err,
               const SpawnOptions& o = {}) {
  std::vector<std::string> argv = {DPSLAM_BINARY, "run"};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, 2);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) ::dup2(devnull, 1);
    if (o.file_size_limit >= 0) {
      // A file-size limit makes write() fail with EFBIG as a full disk fails with ENOSPC: the
      // same error paths, and it works as root and without mounting anything.
      ::signal(SIGXFSZ, SIG_IGN);
      struct rlimit rl {};
      rl.rlim_cur = rl.rlim_max = static_cast<rlim_t>(o.file_size_limit);
      ::setrlimit(RLIMIT_FSIZE, &rl);
    }
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  return pid;
}

struct Exit {
  bool exited = false;  ///< normal exit (else killed by a signal)
  int code = -1;        ///< exit code, or the signal that killed it
  bool timed_out = false;
};

Exit waitFor(pid_t pid, double timeout_s = 600) {
  Exit e;
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      e.timed_out = true;
      return e;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  e.exited = WIFEXITED(status);
  e.code = e.exited ? WEXITSTATUS(status) : WTERMSIG(status);
  return e;
}

struct Result {
  Exit exit;
  std::string err;
  int lines() const { return static_cast<int>(std::count(err.begin(), err.end(), '\n')); }
};

Result runToEnd(const std::vector<std::string>& args, const fs::path& dir,
                const SpawnOptions& o = {}, double timeout_s = 600) {
  const fs::path err = dir / "stderr.txt";
  Result r;
  r.exit = waitFor(spawnRun(args, err, o), timeout_s);
  r.err = slurp(err);
  return r;
}

/// No temporary file left, and every output under its final name is whole: images decode,
/// trajectories and relations parse, summary.json is a finished JSON object.
void expectNoPartialFiles(const fs::path& out) {
  if (!fs::exists(out)) return;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << "temporary file left: " << e.path();
    if (name == "map.png" || name == "map_path.png" || name == "map.pgm") {
      EXPECT_FALSE(cv::imread(e.path().string(), cv::IMREAD_UNCHANGED).empty()) << e.path();
    } else if (name == "trajectory.tum" || name == "trajectory_filtered.tum") {
      EXPECT_NO_THROW(dpslam::readTum(e.path().string())) << e.path();
      const std::string t = slurp(e.path());
      EXPECT_TRUE(t.empty() || t.back() == '\n') << e.path();
    } else if (name == "summary.json") {
      const std::string s = slurp(e.path());
      ASSERT_FALSE(s.empty());
      EXPECT_EQ(s.front(), '{');
      EXPECT_EQ(s[s.find_last_not_of('\n')], '}') << s;
    }
  }
}

std::string summaryOf(const fs::path& out) {
  return slurp(out / "summary.json");
}

std::size_t tumPoses(const fs::path& p) {
  return dpslam::readTum(p.string()).size();
}

std::size_t csvRows(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::size_t n = 0;
  std::getline(in, line);  // header
  while (std::getline(in, line)) ++n;
  return n;
}

/// The integer after "key": in a JSON text, or -1.
long jsonInt(const std::string& json, const std::string& key) {
  const auto p = json.find("\"" + key + "\": ");
  if (p == std::string::npos) return -1;
  return std::strtol(json.c_str() + p + key.size() + 4, nullptr, 10);
}

/// A run long enough to be interrupted: the whole track (1052 steps) with 30 particles.
std::vector<std::string> longRun(const fs::path& out) {
  return {kDefault, "--set",     "filter.particles=30", "--set", "output.progress=off",
          "--out",  out.string()};
}

/// Waits until the run has written its "running" summary and completed some steps.
void waitUntilRunning(const fs::path& out, pid_t pid) {
  for (int i = 0; i < 3000; ++i) {
    if (summaryOf(out).find("\"running\"") != std::string::npos) break;
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, WNOHANG), 0) << "the run ended before it was interrupted";
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
}

void checkInterrupted(int sig, const char* name) {
  const fs::path dir = tempDir(std::string("signal_") + name);
  const fs::path out = dir / "out";
  const pid_t pid = spawnRun(longRun(out), dir / "stderr.txt");
  waitUntilRunning(out, pid);
  ASSERT_EQ(::kill(pid, sig), 0);
  const Exit e = waitFor(pid);
  const std::string err = slurp(dir / "stderr.txt");
  ASSERT_FALSE(e.timed_out);
  ASSERT_TRUE(e.exited) << "killed by signal " << e.code;
  EXPECT_EQ(e.code, 128 + sig) << err;
  EXPECT_NE(err.find(std::string("interrupted by ") + name), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;

  const std::string summary = summaryOf(out);
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"status\": \"interrupted\""), std::string::npos) << summary;
  EXPECT_NE(summary.find(std::string("\"signal\": \"") + name + "\""), std::string::npos);
  const long done = jsonInt(summary, "steps_completed");
  EXPECT_GT(done, 0) << summary;
  EXPECT_LT(done, 1052) << summary;
  // Every output is there, for exactly the completed steps.
  EXPECT_EQ(tumPoses(out / "trajectory.tum"), static_cast<std::size_t>(done));
  EXPECT_EQ(tumPoses(out / "trajectory_filtered.tum"), static_cast<std::size_t>(done));
  EXPECT_EQ(csvRows(out / "stats.csv"), static_cast<std::size_t>(done));
  for (const char* f :
       {"map.png", "map_path.png", "map.gridmap.gz", "map.pgm", "map.yaml", "map.bt", "config.ini"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

TEST(RunFaults, SigintMidRunKeepsTheCompletedStepsMarkedIncomplete) {
  checkInterrupted(SIGINT, "SIGINT");
}

TEST(RunFaults, SigtermMidRunKeepsTheCompletedStepsMarkedIncomplete) {
  checkInterrupted(SIGTERM, "SIGTERM");
}

TEST(RunFaults, SecondSignalEndsAtOnceWithoutClaimingCompletion) {
  const fs::path dir = tempDir("signal_twice");
  const fs::path out = dir / "out";
  const pid_t pid = spawnRun(longRun(out), dir / "stderr.txt");
  waitUntilRunning(out, pid);
  ::kill(pid, SIGINT);
  ::kill(pid, SIGINT);
  const Exit e = waitFor(pid);
  ASSERT_FALSE(e.timed_out);
  // Either the second signal killed it, or the first stop finished before it arrived.
  if (e.exited)
    EXPECT_EQ(e.code, 130);
  else
    EXPECT_EQ(e.code, SIGINT);
  EXPECT_NE(summaryOf(out).find("\"completed\": false"), std::string::npos) << summaryOf(out);
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

TEST(RunFaults, RerunIntoAFolderNeverMixesTwoRuns) {
  // A finished run, then a run into the same folder that stops at step 0 (memory limit): the
  // old outputs must not stay beside the new summary.
  const fs::path dir = tempDir("rerun");
  const fs::path out = dir / "out";
  const std::vector<std::string> base = {kDefault,
                                         "--set",
                                         "input.max_steps=20",
                                         "--set",
                                         "filter.particles=5",
                                         "--set",
                                         "output.progress=off",
                                         "--out",
                                         out.string()};
  ASSERT_EQ(runToEnd(base, dir).exit.code, 0);
  ASSERT_TRUE(fs::exists(out / "map.png"));
  // What a killed run (SIGKILL: no handler runs) leaves: temporaries, cleared by the next run;
  // files that are not outputs stay.
  std::ofstream(out / ".stats.csv.tmp99999") << "step,half a row";
  std::ofstream(out / ".map.png.tmp4242") << "x";
  std::ofstream(out / "notes.txt") << "mine";
  std::vector<std::string> again = base;
  again.insert(again.end(), {"--set", "limits.max_memory_mb=1"});
  const Result r = runToEnd(again, dir);
  EXPECT_EQ(r.exit.code, 1) << r.err;
  EXPECT_NE(r.err.find("[limits] max_memory_mb"), std::string::npos) << r.err;
  EXPECT_EQ(r.lines(), 1) << r.err;
  const std::string summary = summaryOf(out);
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"steps_completed\": 0"), std::string::npos) << summary;
  EXPECT_FALSE(fs::exists(out / "map.png"));
  EXPECT_FALSE(fs::exists(out / "trajectory.tum"));
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

// --- Unwritable and full output folders ----------------------------------------------------

const std::vector<std::string> kQuick = {
    "--set", "input.max_steps=150", "--set", "filter.particles=10", "--set", "output.progress=off"};

std::vector<std::string> quickRun(const std::string& out) {
  std::vector<std::string> a = {kDefault};
  a.insert(a.end(), kQuick.begin(), kQuick.end());
  a.insert(a.end(), {"--out", out});
  return a;
}

void expectCleanFailure(const Result& r, const std::string& names) {
  EXPECT_TRUE(r.exit.exited) << "killed by signal " << r.exit.code << ": " << r.err;
  EXPECT_NE(r.exit.code, 0);
  EXPECT_EQ(r.lines(), 1) << r.err;
  EXPECT_NE(r.err.find(names), std::string::npos) << r.err;
}

TEST(RunFaults, OutputFolderUnderARegularFileIsAClearError) {
  const fs::path dir = tempDir("under_file");
  std::ofstream(dir / "plain.txt") << "a file, not a folder\n";
  const fs::path out = dir / "plain.txt" / "out";
  const Result r = runToEnd(quickRun(out.string()), dir);
  expectCleanFailure(r, out.string());
  EXPECT_EQ(slurp(dir / "plain.txt"), "a file, not a folder\n");
  fs::remove_all(dir);
}

TEST(RunFaults, OutputFolderInProcIsAClearError) {
  // /proc refuses new files and folders, even to root.
  const fs::path dir = tempDir("proc");
  const std::string out = "/proc/dpslam-test-output-" + std::to_string(::getpid());
  const Result r = runToEnd(quickRun(out), dir);
  expectCleanFailure(r, out);
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}

/// Runs `script` in a private mount namespace (so mounts vanish with it). False if this
/// machine does not allow it (no unshare, or no privilege to mount).
bool inMountNamespace(const std::string& script) {
  const std::string cmd = "unshare -m --propagation private sh -e -c '" + script + "'";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

bool canMountTmpfs(const fs::path& dir) {
  fs::create_directories(dir / "probe");
  return inMountNamespace("mount -t tmpfs -o size=64k tmpfs " + (dir / "probe").string());
}

std::string shellArgs(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += " \"" + a + "\"";
  return s;
}

TEST(RunFaults, ReadOnlyOutputFolderIsAClearError) {
  const fs::path dir = tempDir("read_only");
  const fs::path out = dir / "ro";
  fs::create_directories(out);
  if (::geteuid() != 0) {
    // Not root: permissions are enforced.
    fs::permissions(out, fs::perms::owner_read | fs::perms::owner_exec);
    const Result r = runToEnd(quickRun(out.string()), dir);
    fs::permissions(out, fs::perms::owner_all);
    expectCleanFailure(r, out.string());
    EXPECT_TRUE(fs::is_empty(out));
    fs::remove_all(dir);
    return;
  }
  // Root ignores permissions (chmod would prove nothing): mount a read-only tmpfs there.
  if (!canMountTmpfs(dir))
    GTEST_SKIP() << "running as root without the privilege to mount a read-only tmpfs "
                    "(unshare -m): a read-only folder cannot be made here";
  const fs::path err = dir / "stderr.txt", rc = dir / "rc.txt", listing = dir / "listing.txt";
  ASSERT_TRUE(inMountNamespace("mount -t tmpfs -o ro,size=64k tmpfs " + out.string() +
                               "; set +e; \"" + DPSLAM_BINARY + "\" run" +
                               shellArgs(quickRun(out.string())) + " 2> " + err.string() +
                               " > /dev/null; echo $? > " + rc.string() + "; ls -a " +
                               out.string() + " > " + listing.string()));
  Result r;
  r.exit.exited = true;
  r.exit.code = std::stoi(slurp(rc));
  r.err = slurp(err);
  expectCleanFailure(r, out.string());
  EXPECT_NE(r.err.find("Read-only file system"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(listing), ".\n..\n");
  fs::remove_all(dir);
}

TEST(RunFaults, FileSizeLimitMidOutputsFailsCleanly) {
  // write() fails with EFBIG beyond 8 KB: summary.json and config.ini fit, stats.csv (150
  // rows) does not. The run must fail naming the file, leave no temporary, and its
  // summary.json must not claim success.
  const fs::path dir = tempDir("fsize");
  const fs::path out = dir / "out";
  SpawnOptions o;
  o.file_size_limit = 8 * 1024;
  const Result r = runToEnd(quickRun(out.string()), dir, o);
  expectCleanFailure(r, "stats.csv");
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  const std::string summary = summaryOf(out);
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"status\": \"failed\""), std::string::npos) << summary;
  // stats.csv grows by a row per step: it failed mid-run, after the steps it holds.
  const long done = jsonInt(summary, "steps_completed");
  EXPECT_GT(done, 0) << summary;
  EXPECT_LT(done, 150) << summary;
  EXPECT_FALSE(fs::exists(out / "stats.csv"));
  EXPECT_FALSE(fs::exists(out / "map.png"));
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

TEST(RunFaults, FileSizeLimitOnTheMapWritersFailsCleanly) {
  // 16 KB: the per-step outputs fit, the PGM map (about 33 KB) does not.
  const fs::path dir = tempDir("fsize_maps");
  const fs::path out = dir / "out";
  SpawnOptions o;
  o.file_size_limit = 16 * 1024;
  const Result r = runToEnd(quickRun(out.string()), dir, o);
  expectCleanFailure(r, out.string());
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_NE(summaryOf(out).find("\"completed\": false"), std::string::npos);
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

TEST(RunFaults, FullDiskFailsCleanly) {
  // A real ENOSPC: a 48 KB tmpfs as the output folder.
  const fs::path dir = tempDir("full");
  if (!canMountTmpfs(dir))
    GTEST_SKIP() << "no privilege to mount a tmpfs (unshare -m); the file-size-limit tests "
                    "cover the same error paths";
  const fs::path out = dir / "out", keep = dir / "kept";
  fs::create_directories(out);
  const fs::path err = dir / "stderr.txt", rc = dir / "rc.txt";
  ASSERT_TRUE(inMountNamespace("mount -t tmpfs -o size=48k tmpfs " + out.string() + "; set +e; \"" +
                               DPSLAM_BINARY + "\" run" + shellArgs(quickRun(out.string())) +
                               " 2> " + err.string() + " > /dev/null; echo $? > " + rc.string() +
                               "; cp -a " + out.string() + " " + keep.string()));
  Result r;
  r.exit.exited = true;
  r.exit.code = std::stoi(slurp(rc));
  r.err = slurp(err);
  expectCleanFailure(r, out.string());
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  // The summary is the "running" marker or the failure report: never completed.
  EXPECT_NE(summaryOf(keep).find("\"completed\": false"), std::string::npos) << summaryOf(keep);
  if (summaryOf(keep).find("\"status\": \"failed\"") != std::string::npos) {  // it fitted
    EXPECT_GT(jsonInt(summaryOf(keep), "steps_completed"), 0) << summaryOf(keep);
    EXPECT_LE(jsonInt(summaryOf(keep), "steps_completed"), 150) << summaryOf(keep);
  }
  expectNoPartialFiles(keep);
  fs::remove_all(dir);
}

// --- Absurd inputs ---------------------------------------------------------------------------

/// A CARMEN log: ODOM and FLASER lines of a robot driving along x in a corridor; `range(i, k)`
/// gives reading k of scan i, `pose(i)` the odometry x of scan i.
template <class Range, class X>
void writeCarmen(const fs::path& p, int scans, const std::string& header, Range range, X pose) {
  std::ofstream f(p);
  f << header;
  for (int i = 0; i < scans; ++i) {
    const double t = 1000.0 + i * 0.2, x = pose(i);
    f << "ODOM " << x << " 0 0 0.5 0 0 " << t << " host " << t << "\n";
    f << "FLASER 180";
    for (int k = 0; k < 180; ++k) f << " " << range(i, k);
    f << " " << x << " 0 0 " << x << " 0 0 " << t << " host " << t << "\n";
  }
}

std::vector<std::string> laserRun(const fs::path& log, const fs::path& out,
                                  const std::vector<std::string>& extra = {}) {
  const fs::path ini = out.parent_path() / "laser.ini";
  std::ofstream(ini) << "[input]\nlog = " << log.string() << "\nsensor = laser\n"
                     << "[filter]\nparticles = 5\nseed = 3\n[motion]\nmodel = thrun\n"
                     << "[sensor]\nmodel = penetration\nresolution_m = 0.1\nbeam_stride = 4\n"
                     << "[output]\nprogress = off\n";
  std::vector<std::string> a = {ini.string(), "--out", out.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(RunFaults, BillionMetreRangesAreCappedNotTraced) {
  // The log declares a 10^12 m laser and reads 10^9 m on most beams: tracing them would take
  // hours and the map would span the solar system. They become no-return readings.
  const fs::path dir = tempDir("billion");
  const fs::path log = dir / "far.clf", out = dir / "out";
  writeCarmen(
      log, 30, "PARAM robot_front_laser_max 1e12\n",
      [](int, int k) { return k % 10 == 0 ? 2.5 : 1e9; }, [](int i) { return 0.05 * i; });
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = runToEnd(laserRun(log, out), dir, {}, 300);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(r.exit.timed_out);
  ASSERT_EQ(r.exit.code, 0) << r.err;
  EXPECT_LT(s, 120);
  EXPECT_NE(r.err.find("beyond [limits] max_range_m = 200 m"), std::string::npos) << r.err;
  const std::string summary = summaryOf(out);
  EXPECT_NE(summary.find("\"completed\": true"), std::string::npos);
  EXPECT_EQ(jsonInt(summary, "beyond_range_limit"), 30 * 162) << summary;
  fs::remove_all(dir);
}

TEST(RunFaults, TeleportingOdometryIsRefusedBeforeTheRun) {
  const fs::path dir = tempDir("teleport");
  const fs::path log = dir / "jump.clf", out = dir / "out";
  // At scan 12 the odometry jumps 5 km.
  writeCarmen(
      log, 25, "", [](int, int k) { return 1.0 + 0.01 * k; },
      [](int i) { return i < 12 ? 0.05 * i : 5000.0 + 0.05 * i; });
  const Result r = runToEnd(laserRun(log, out), dir);
  expectCleanFailure(r, log.string() + ": step 12");
  EXPECT_NE(r.err.find("[limits] max_odometry_jump_m"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "summary.json"));  // refused before any output
  fs::remove_all(dir);
}

TEST(RunFaults, TeleportWithTheJumpCheckOffStopsAtTheMapLimit) {
  // With the jump check off, the teleport would make the map's bounding box 5 km wide
  // (about 3 million cells at 10 cm): the run stops before that step, keeping steps 0-11.
  const fs::path dir = tempDir("teleport_map");
  const fs::path log = dir / "jump.clf", out = dir / "out";
  writeCarmen(
      log, 25, "", [](int, int k) { return 1.0 + 0.01 * k; },
      [](int i) { return i < 12 ? 0.05 * i : 5000.0 * (1 + 0.001 * i); });
  const Result r = runToEnd(
      laserRun(log, out,
               {"--set", "limits.max_odometry_jump_m=0", "--set", "limits.max_map_cells=1000000"}),
      dir);
  expectCleanFailure(r, log.string() + ": step 12");
  EXPECT_NE(r.err.find("[limits] max_map_cells = 1000000"), std::string::npos) << r.err;
  const std::string summary = summaryOf(out);
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"status\": \"stopped at a limit\""), std::string::npos) << summary;
  EXPECT_EQ(jsonInt(summary, "steps_completed"), 12) << summary;
  EXPECT_EQ(tumPoses(out / "trajectory.tum"), 12u);
  EXPECT_FALSE(cv::imread((out / "map.png").string()).empty());
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

TEST(RunFaults, TeleportThatTheMotionNoiseSpreadsStopsAtTheMapLimitBeforeTheStep) {
  // The same 5 km teleport under the default limit (10^8 cells): the particles' noise-free
  // poses fit, but the motion noise of a 5 km move spreads the proposals over kilometres, so
  // the map would outgrow the limit while the step is drawn. The step is refused before the
  // filter changes: the run stops as before a step, keeping steps 0-11 (flat and hierarchical).
  for (const std::string mode : {"flat", "hierarchical"}) {
    SCOPED_TRACE(mode);
    const fs::path dir = tempDir("teleport_noise_" + mode);
    const fs::path log = dir / "jump.clf", out = dir / "out";
    writeCarmen(
        log, 25, "", [](int, int k) { return 1.0 + 0.01 * k; },
        [](int i) { return i < 12 ? 0.05 * i : 5000.0 * (1 + 0.001 * i); });
    const Result r =
        runToEnd(laserRun(log, out,
                          {"--set", "limits.max_odometry_jump_m=0", "--set", "filter.mode=" + mode,
                           "--set", "hierarchy.segment_steps=5"}),
                 dir);
    expectCleanFailure(r, log.string() + ": step 12");
    EXPECT_NE(r.err.find("[limits] max_map_cells = 100000000"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("stopped after 12 of 25 steps"), std::string::npos) << r.err;
    const std::string summary = summaryOf(out);
    EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
    EXPECT_NE(summary.find("\"status\": \"stopped at a limit\""), std::string::npos) << summary;
    EXPECT_NE(summary.find("[limits] max_map_cells"), std::string::npos) << summary;
    EXPECT_EQ(jsonInt(summary, "steps_completed"), 12) << summary;
    EXPECT_LE(jsonInt(summary, "map_cells"), 100000000) << summary;
    EXPECT_EQ(tumPoses(out / "trajectory.tum"), 12u);
    EXPECT_EQ(tumPoses(out / "trajectory_filtered.tum"), 12u);
    EXPECT_EQ(csvRows(out / "stats.csv"), mode == "flat" ? 12u : 12u + 3u);  // + high level
    for (const char* f : {"map.png", "map_path.png", "map.gridmap.gz", "map.pgm", "map.yaml",
                          "map.bt", "config.ini"})
      EXPECT_TRUE(fs::exists(out / f)) << f;
    EXPECT_FALSE(cv::imread((out / "map.png").string()).empty());
    expectNoPartialFiles(out);
    fs::remove_all(dir);
  }
}

TEST(RunFaults, MapLimitStopsTheTrackMidRun) {
  // Before each step the particles' box, widened by the sensor reach (5.2 m here), must fit:
  // the track's first 400 steps need 45,600 cells at 5 cm; allow 45,000.
  const fs::path dir = tempDir("map_limit");
  const fs::path out = dir / "out";
  std::vector<std::string> a = quickRun(out.string());
  a.insert(a.end(), {"--set", "input.max_steps=400", "--set", "limits.max_map_cells=45000", "--set",
                     "sensor.model=penetration"});
  const Result r = runToEnd(a, dir);
  expectCleanFailure(r, "[limits] max_map_cells = 45000");
  const std::string summary = summaryOf(out);
  const long done = jsonInt(summary, "steps_completed");
  EXPECT_GT(done, 10) << summary;
  EXPECT_LT(done, 400) << summary;
  EXPECT_LE(jsonInt(summary, "map_cells"), 45000) << summary;
  EXPECT_EQ(tumPoses(out / "trajectory.tum"), static_cast<std::size_t>(done));
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

TEST(RunFaults, FilterLargerThanMemoryIsRefusedNamingTheKey) {
  const fs::path dir = tempDir("huge_filter");
  std::vector<std::string> a = quickRun((dir / "out").string());
  a.insert(a.end(),
           {"--set", "filter.particles=10000000", "--set", "filter.proposals_per_particle=1000"});
  const Result r = runToEnd(a, dir);
  expectCleanFailure(r, "[filter] particles");
  EXPECT_NE(r.err.find("[limits] max_memory_mb"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(RunFaults, OctomapLargerThanTheMemoryLimitIsRefusedNotBuilt) {
  // 1 cm cells extruded 100 m high: 10,000 voxels per occupied cell, some 2 GB. The run keeps
  // its other outputs and fails naming the key, instead of filling the memory.
  const fs::path dir = tempDir("octomap");
  const fs::path ini = dir / "binary.ini", out = dir / "out";
  std::string text = slurp(kDefault);
  text.replace(text.find("../datasets"), 11, kSource + "/datasets");
  std::ofstream(ini) << text;
  const Result r = runToEnd(
      {ini.string(), "--set", "sensor.model=thesis-binary", "--set", "sensor.resolution_m=0.01",
       "--set", "input.max_steps=300", "--set", "filter.particles=10", "--set",
       "limits.max_memory_mb=400", "--set", "output.octomap_height_m=100", "--set",
       "output.progress=off", "--out", out.string()},
      dir);
  expectCleanFailure(r, (out / "map.bt").string() + ": ");
  EXPECT_NE(r.err.find("[output] octomap_height_m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not written: map.bt"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "map.bt"));
  EXPECT_EQ(tumPoses(out / "trajectory.tum"), 300u);
  for (const char* f : {"map.png", "map_path.png", "map.gridmap.gz", "map.pgm", "map.yaml"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // A limit, not a failure: the summary says so and names the output left out.
  const std::string summary = summaryOf(out);
  EXPECT_NE(summary.find("\"status\": \"stopped at a limit\""), std::string::npos) << summary;
  EXPECT_EQ(jsonInt(summary, "steps_completed"), 300) << summary;
  const auto nw = summary.find("\"outputs_not_written\": {");
  ASSERT_NE(nw, std::string::npos) << summary;
  EXPECT_NE(summary.find("\"map.bt\": ", nw), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"map.png\": ", nw), std::string::npos) << summary;
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

/// The rss_mb column of stats.csv, one value per step.
std::vector<double> rssPerStep(const fs::path& stats) {
  std::ifstream in(stats);
  std::string line;
  std::getline(in, line);
  std::size_t column = 0;
  for (std::size_t p = 0; p < line.find("rss_mb"); ++p) column += line[p] == ',';
  std::vector<double> v;
  while (std::getline(in, line)) {
    std::size_t p = 0;
    for (std::size_t c = 0; c < column; ++c) p = line.find(',', p) + 1;
    v.push_back(std::strtod(line.c_str() + p, nullptr));
  }
  return v;
}

TEST(RunFaults, MemoryLimitMidRunStopsAtTheLimitAndKeepsTheMap) {
  // The memory a run uses depends on the build (sanitizers, allocator): a first run measures
  // it, and the limit is set between the resident memory at step 10 and at the end, plus the
  // 12 MB the map writers take. The run must stop before a step, keeping the steps done and
  // every output, the map included (the stop keeps room for its export).
  const fs::path dir = tempDir("memory_mid_run");
  const fs::path probe = dir / "probe", out = dir / "out";
  const std::vector<std::string> base = {kDefault, "--set", "input.max_steps=200", "--set",
                                         "output.progress=off"};
  std::vector<std::string> a = base;
  a.insert(a.end(), {"--out", probe.string()});
  ASSERT_EQ(runToEnd(a, dir).exit.code, 0);
  const std::vector<double> rss = rssPerStep(probe / "stats.csv");
  ASSERT_EQ(rss.size(), 200u);
  ASSERT_GT(rss.back(), rss[10] + 2) << "the run's memory does not grow: nothing to test";
  const long limit = std::lround((rss[10] + rss.back()) / 2 + 12);
  a = base;
  a.insert(a.end(),
           {"--set", "limits.max_memory_mb=" + std::to_string(limit), "--out", out.string()});
  const Result r = runToEnd(a, dir);
  expectCleanFailure(r, "[limits] max_memory_mb = " + std::to_string(limit) + " MB");
  EXPECT_NE(r.err.find("stopped after"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("not written"), std::string::npos) << r.err;
  const std::string summary = summaryOf(out);
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"status\": \"stopped at a limit\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("[limits] max_memory_mb"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("outputs_not_written"), std::string::npos) << summary;
  const long done = jsonInt(summary, "steps_completed");
  EXPECT_GT(done, 10) << summary;
  EXPECT_LT(done, 200) << summary;
  EXPECT_EQ(tumPoses(out / "trajectory.tum"), static_cast<std::size_t>(done));
  EXPECT_EQ(tumPoses(out / "trajectory_filtered.tum"), static_cast<std::size_t>(done));
  EXPECT_EQ(csvRows(out / "stats.csv"), static_cast<std::size_t>(done));
  for (const char* f :
       {"map.png", "map_path.png", "map.gridmap.gz", "map.pgm", "map.yaml", "map.bt", "config.ini"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  expectNoPartialFiles(out);
  fs::remove_all(dir);
}

TEST(RunFaults, LimitKeysAreValidated) {
  const fs::path dir = tempDir("limit_keys");
  for (const auto& [set, key] : std::vector<std::pair<std::string, std::string>>{
           {"limits.max_range_m=-1", "[limits] max_range_m"},
           {"limits.max_map_cells=0", "[limits] max_map_cells"},
           {"limits.max_map_cells=9999999999999", "[limits] max_map_cells"},
           {"limits.max_memory_mb=abc", "[limits] max_memory_mb"},
           {"limits.max_odometry_jumps_m=1", "[limits] max_odometry_jumps_m: unknown key"},
           {"filter.initial_pose=1e300 0 0", "[filter] initial_pose"}}) {
    std::vector<std::string> a = quickRun((dir / "out").string());
    a.insert(a.end(), {"--set", set});
    const Result r = runToEnd(a, dir);
    expectCleanFailure(r, key);
  }
  fs::remove_all(dir);
}

}  // namespace
