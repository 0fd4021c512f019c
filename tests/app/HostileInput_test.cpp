// Hostile inputs given to the real binary: paths that are not regular files (a FIFO blocks the
// open or the reads, /dev/zero never ends, a folder reads as empty), a file that is one endless
// line, a config with a key twice, an empty --out, a bad --set value. In every case: a one-line
// error naming the file (and line or key) or the --set, exit != 0, no output written, within a
// time and address-space bound that catches a hang or a read of the whole input into memory.

#include "tests/app/BoundedRun.h"
#include "tests/app/Sanitized.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;
const std::string kDefault = kSource + "/config/default.ini";
const std::string kGroundTruth = kSource + "/datasets/track/track.groundtruth.tum";

using dpslam::test::kAsan;

/// Address space of the child (not under AddressSanitizer, which reserves terabytes): twice
/// what a short run needs, half of the 2 GiB line below. An input read whole into memory fails
/// there instead of filling the machine's memory.
constexpr rlim_t kAddressSpaceBytes = rlim_t{1} << 30;
/// The child's peak resident memory must stay below this (checked under AddressSanitizer too).
constexpr long kMaxResidentKb = 768L << 10;
/// A refusal takes well under a second; a child still running after this hangs.
constexpr double kTimeoutS = 60;
/// A regular file of one line of this many bytes (sparse: no disk space, and no newline).
constexpr off_t kHugeLineBytes = off_t{2} << 30;

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_hostile_", name);
}

using dpslam::test::slurp;

using Result = dpslam::test::BoundedResult;

/// Runs `dpslam ARGS` in `dir`, stderr to dir/stderr.txt, under kAddressSpaceBytes; killed
/// after kTimeoutS.
Result runDpslam(const std::vector<std::string>& args, const fs::path& dir) {
  return dpslam::test::runBounded(args, dir, kTimeoutS, kAddressSpaceBytes,
                                  std::chrono::milliseconds(20));
}

/// A clean refusal: no hang, bounded memory, exit 1, one line holding every one of `says`.
void expectRefused(const Result& r, const std::vector<std::string>& says) {
  ASSERT_FALSE(r.timed_out) << "still running after " << kTimeoutS << " s (hangs): " << r.err;
  EXPECT_LT(r.max_resident_kb, kMaxResidentKb) << r.err;
  EXPECT_TRUE(r.exited) << "killed by signal " << r.code << ": " << r.err;
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.lines(), 1) << r.err;
  for (const std::string& s : says) EXPECT_NE(r.err.find(s), std::string::npos) << r.err;
}

/// `dpslam run` arguments of a short run of the default config into `out`, plus `extra`.
std::vector<std::string> shortRun(const fs::path& out, const std::vector<std::string>& extra) {
  std::vector<std::string> a = {"run",   kDefault,
                                "--set", "input.max_steps=5",
                                "--set", "filter.particles=5",
                                "--set", "output.progress=off",
                                "--out", out.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::string makeFifo(const fs::path& p) {
  EXPECT_EQ(::mkfifo(p.c_str(), 0644), 0) << p;
  return p.string();
}

/// A file of `bytes` zero bytes that takes no disk space: one line, never a newline.
std::string hugeLine(const fs::path& p, off_t bytes = kHugeLineBytes) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  EXPECT_GE(fd, 0) << p;
  EXPECT_EQ(::ftruncate(fd, bytes), 0) << p;
  ::close(fd);
  return p.string();
}

/// A process that writes `text` into the FIFO `path` over and over (once a reader opens it)
/// until it is killed.
pid_t fifoWriter(const std::string& path, const std::string& text) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGPIPE, SIG_IGN);
    for (;;) {
      const int fd = ::open(path.c_str(), O_WRONLY);
      if (fd < 0) ::_exit(1);
      while (::write(fd, text.data(), text.size()) > 0) {
      }
      ::close(fd);
    }
  }
  return pid;
}

void stop(pid_t pid) {
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

// --- Paths that are not regular files -------------------------------------------------------

TEST(HostileInput, LogThatIsAFifoWithoutAWriterIsRefused) {
  const fs::path dir = tempDir("fifo_log");
  const std::string fifo = makeFifo(dir / "log.fifo");
  expectRefused(runDpslam(shortRun(dir / "out", {"--set", "input.log=" + fifo}), dir),
                {fifo + ": is a FIFO", "not a regular file"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, LogThatIsAFifoWithAWriterIsRefused) {
  // The writer feeds a rawlog; its reader (the format detection, then the sandbox child
  // opening the path again) would wait for data or for the end of a stream that never ends.
  const fs::path dir = tempDir("fifo_log_writer");
  const std::string fifo = makeFifo(dir / "log.fifo");
  const pid_t writer = fifoWriter(fifo, slurp(kSource + "/datasets/track/track.rawlog"));
  const Result r = runDpslam(shortRun(dir / "out", {"--set", "input.log=" + fifo}), dir);
  stop(writer);
  expectRefused(r, {fifo + ": is a FIFO", "not a regular file"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, ConfigThatIsAFifoIsRefused) {
  const fs::path dir = tempDir("fifo_config");
  const std::string fifo = makeFifo(dir / "config.ini");
  expectRefused(runDpslam({"run", fifo, "--out", (dir / "out").string()}, dir),
                {fifo + ": is a FIFO", "not a regular config file"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, ConfigThatIsAFolderIsRefusedAsAFolder) {
  // It read as an empty config: "[input] log: required key is missing".
  const fs::path dir = tempDir("folder_config");
  fs::create_directories(dir / "config.ini");
  const std::string cfg = (dir / "config.ini").string();
  const Result r = runDpslam({"run", cfg, "--out", (dir / "out").string()}, dir);
  expectRefused(r, {cfg + ": is a folder, not a config file"});
  EXPECT_EQ(r.err.find("required key"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, CharacterDevicesAsConfigOrLogAreRefused) {
  // /dev/zero never ends and holds no newline: read as a config or a CARMEN log, it filled
  // gigabytes of memory.
  const fs::path dir = tempDir("dev_zero");
  expectRefused(runDpslam({"run", "/dev/zero", "--out", (dir / "out").string()}, dir),
                {"/dev/zero: is a character device", "not a regular config file"});
  expectRefused(
      runDpslam(shortRun(dir / "out", {"--set", "input.log=/dev/zero", "--set",
                                       "input.format=carmen", "--set", "limits.max_memory_mb=500"}),
                dir),
      {"/dev/zero: is a character device", "not a regular file"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, ZerosGivenAsARawlogAreAnErrorAtTheFirstEntry) {
  // /dev/zero with the format given (no detection reads it first) is refused as a device; a
  // regular file of zeros (here 1 TiB, sparse) fails at its first object, without reading the
  // rest: the sandbox sized its memory budget by reading the whole file (about 1 s per GB).
  const fs::path dir = tempDir("zero_rawlog");
  const std::vector<std::string> rawlog = {"--set", "input.format=rawlog", "--set",
                                           "limits.max_memory_mb=500"};
  std::vector<std::string> extra = rawlog;
  extra.insert(extra.end(), {"--set", "input.log=/dev/zero"});
  expectRefused(runDpslam(shortRun(dir / "out", extra), dir),
                {"/dev/zero: is a character device", "not a regular file"});
  const std::string zeros = hugeLine(dir / "zeros.rawlog", off_t{1} << 40);
  extra = rawlog;
  extra.insert(extra.end(), {"--set", "input.log=" + zeros});
  expectRefused(runDpslam(shortRun(dir / "out", extra), dir),
                {zeros + ": entry 0: cannot deserialise"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, EvalInputsThatAreNotRegularFilesAreRefused) {
  const fs::path dir = tempDir("eval_inputs");
  const std::string fifo = makeFifo(dir / "input.fifo");
  const std::string json = (dir / "eval.json").string();
  expectRefused(
      runDpslam({"eval", "--traj", "/dev/zero", "--gt", kGroundTruth, "--json", json}, dir),
      {"/dev/zero: is a character device"});
  expectRefused(runDpslam({"eval", "--traj", kGroundTruth, "--gt", fifo, "--json", json}, dir),
                {fifo + ": is a FIFO"});
  expectRefused(
      runDpslam({"eval", "--traj", kGroundTruth, "--relations", fifo, "--json", json}, dir),
      {fifo + ": is a FIFO"});
  const std::string world = kSource + "/datasets/track/track.world.png";
  const std::string folder = (dir / "map.png").string();
  fs::create_directories(folder);
  expectRefused(runDpslam({"eval", "--map", folder, "--gt-map", world, "--resolution", "0.05",
                           "--json", json},
                          dir),
                {folder + ": is a folder, not a file"});
  expectRefused(
      runDpslam({"eval", "--map", world, "--gt-map", fifo, "--resolution", "0.05", "--json", json},
                dir),
      {fifo + ": is a FIFO"});
  EXPECT_FALSE(fs::exists(json));
  fs::remove_all(dir);
}

// --- Endless lines ---------------------------------------------------------------------------

const std::string kLineTooLong = ":1: line longer than 1048576 bytes";

TEST(HostileInput, LogOfOneHugeLineIsAnErrorNamingTheLine) {
  const fs::path dir = tempDir("huge_log");
  const std::string log = hugeLine(dir / "huge.log");
  for (const char* format : {"carmen", "dpslam"})
    expectRefused(runDpslam(shortRun(dir / "out", {"--set", "input.log=" + log, "--set",
                                                   std::string("input.format=") + format}),
                            dir),
                  {log + kLineTooLong});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, EvalInputOfOneHugeLineIsAnErrorNamingTheLine) {
  const fs::path dir = tempDir("huge_eval");
  const std::string huge = hugeLine(dir / "huge.txt");
  const std::string json = (dir / "eval.json").string();
  expectRefused(runDpslam({"eval", "--traj", huge, "--gt", kGroundTruth, "--json", json}, dir),
                {huge + kLineTooLong});
  expectRefused(runDpslam({"eval", "--traj", kGroundTruth, "--gt", huge, "--json", json}, dir),
                {huge + kLineTooLong});
  expectRefused(
      runDpslam({"eval", "--traj", kGroundTruth, "--relations", huge, "--json", json}, dir),
      {huge + kLineTooLong});
  EXPECT_FALSE(fs::exists(json));
  fs::remove_all(dir);
}

TEST(HostileInput, ConfigOfOneHugeLineIsAnErrorNamingTheFile) {
  const fs::path dir = tempDir("huge_config");
  const std::string cfg = hugeLine(dir / "huge.ini");
  expectRefused(runDpslam({"run", cfg, "--out", (dir / "out").string()}, dir),
                {cfg + ": config file larger than 16777216 bytes"});
  // Within the size limit, a line longer than 1 MiB is an error naming it.
  const std::string long_line = (dir / "long.ini").string();
  std::ofstream(long_line) << "[input]\nlog = " << std::string(std::size_t{3} << 20, 'x') << "\n";
  expectRefused(runDpslam({"run", long_line, "--out", (dir / "out").string()}, dir),
                {long_line + ":2: line longer than 1048576 bytes"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// --- Config keys, --out and --set -------------------------------------------------------------

TEST(HostileInput, KeyGivenTwiceInASectionIsAnErrorNamingBothLines) {
  // MRPT kept the last value: the first was ignored without a word.
  const fs::path dir = tempDir("duplicate_key");
  const std::string cfg = (dir / "twice.ini").string();
  std::ofstream(cfg) << "[input]\nlog = " << kSource << "/datasets/track/track.rawlog\n"
                     << "max_steps = 5\n[filter]\nparticles = 5\n; more\nparticles = 7\n";
  expectRefused(runDpslam({"run", cfg, "--out", (dir / "out").string()}, dir),
                {cfg + ":7: key 'particles' of [filter] given twice (lines 5 and 7)"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, EmptyOutIsRefused) {
  // It was taken as "not given": the run wrote to the config's [output] dir (out/default).
  const fs::path dir = tempDir("empty_out");
  const Result r = runDpslam(shortRun("", {}), dir);
  expectRefused(r, {"--out ''"});
  EXPECT_FALSE(fs::exists(dir / "out")) << r.err;
  fs::remove_all(dir);
}

TEST(HostileInput, SetErrorNamesTheSetNotTheConfigFile) {
  const fs::path dir = tempDir("set_error");
  const Result r = runDpslam(shortRun(dir / "out", {"--set", "filter.particles=0"}), dir);
  expectRefused(r, {"--set filter.particles=0 [filter] particles: 0 is outside"});
  EXPECT_EQ(r.err.find("default.ini"), std::string::npos) << r.err;
  const Result c = runDpslam(shortRun(dir / "out", {"--set", "filter.resampling=nope"}), dir);
  expectRefused(c, {"--set filter.resampling=nope [filter] resampling: 'nope' is not one of"});
  // The same value written in the file is blamed on the file.
  const std::string cfg = (dir / "zero.ini").string();
  std::ofstream(cfg) << "[input]\nlog = " << kSource << "/datasets/track/track.rawlog\n"
                     << "[filter]\nparticles = 0\n";
  expectRefused(runDpslam({"run", cfg, "--out", (dir / "out").string()}, dir),
                {cfg + " [filter] particles: 0 is outside"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(HostileInput, ExportFinerThanTheMapIsRefused) {
  // It was exported at the map's own cells without a word (issue 30, item 14).
  const fs::path dir = tempDir("export_finer");
  for (const char* v : {"0.01", "1e-6"}) {
    const Result r = runDpslam(
        shortRun(dir / "out", {"--set", std::string("output.export_resolution_m=") + v}), dir);
    expectRefused(r, {"[output] export_resolution_m: ", "finer than the map's cells (0.05 m)"});
    EXPECT_FALSE(fs::exists(dir / "out")) << r.err;
  }
  // A coarser export is accepted.
  const Result ok =
      runDpslam(shortRun(dir / "out", {"--set", "output.export_resolution_m=0.1"}), dir);
  EXPECT_EQ(ok.code, 0) << ok.err;
  fs::remove_all(dir);
}

TEST(HostileInput, EvalCoordinatesBeyondAnyPathAreRefused) {
  // 1e308 m gave an ATE of "n/a" and exit 0 (issue 30, item 15): the squares overflow.
  const fs::path dir = tempDir("eval_huge");
  const std::string traj = (dir / "traj.tum").string(), gt = (dir / "gt.tum").string();
  std::ofstream(traj) << "1 0 0 0 0 0 0 1\n2 1e308 0 0 0 0 0 1\n";
  std::ofstream(gt) << "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 1\n";
  expectRefused(runDpslam({"eval", "--traj", traj, "--gt", gt}, dir),
                {traj + ":2: column 2 is 1e+308 m"});
  fs::remove_all(dir);
}

TEST(HostileInput, ASecondRunIntoTheSameOutIsRefusedWhileTheFirstWrites) {
  // The second run used to exit 0, and the first then failed renaming its outputs and wrote
  // "failed" over the second's result (issue 30, item 6). The first run is held stopped
  // (SIGSTOP) while the second tries, so the overlap does not depend on the machine's speed.
  const fs::path dir = tempDir("two_writers");
  const fs::path out = dir / "out";
  fs::create_directories(dir / "first");
  Result second;
  bool tried = false;
  const Result first = dpslam::test::runBounded(
      {"run", kDefault, "--set", "input.max_steps=300", "--set", "filter.particles=10", "--set",
       "output.progress=off", "--out", out.string()},
      dir / "first", kTimeoutS, kAddressSpaceBytes, std::chrono::milliseconds(5),
      [&](pid_t pid, double) {
        if (tried || slurp(out / "summary.json").find("\"running\"") == std::string::npos) return;
        ::kill(pid, SIGSTOP);
        second = runDpslam(shortRun(out, {}), dir);
        ::kill(pid, SIGCONT);
        tried = true;
      });
  ASSERT_TRUE(tried) << "the first run ended before its summary said it was running: " << first.err;
  expectRefused(second, {out.string() + ": another dpslam run is writing into this folder"});
  EXPECT_EQ(first.code, 0) << first.err;
  EXPECT_NE(slurp(out / "summary.json").find("\"status\": \"completed\""), std::string::npos);
  // Once the first has ended, the folder is free again.
  EXPECT_EQ(runDpslam(shortRun(out, {}), dir).code, 0);
  fs::remove_all(dir);
}

TEST(HostileInput, ErrorsQuoteRawBytesEscapedAndCutLongValues) {
  // Errors echoed control characters, ESC, NUL (which cut the message off), bytes that are not
  // UTF-8, and a value of any length in full (issue 30, item 16).
  const fs::path dir = tempDir("raw_bytes");
  const std::string gt = (dir / "gt.tum").string(), traj = (dir / "traj.tum").string();
  std::ofstream(gt) << "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 1\n";
  std::ofstream(traj, std::ios::binary) << "1 0 0 0 0 0 0 1\n"
                                        << std::string("2 0 0\x1b\x00\xff\x07 0 0 0 0 1\n", 20);
  const Result r = runDpslam({"eval", "--traj", traj, "--gt", gt}, dir);
  expectRefused(r, {traj + ":2: column 3 '0\\x1b\\x00\\xff\\x07' is not a number"});
  for (const char c : r.err) EXPECT_TRUE(c == '\n' || (c >= 0x20 && c < 0x7f)) << r.err;
  // Valid UTF-8 is kept.
  const std::string cfg = (dir / "utf8.ini").string();
  std::ofstream(cfg) << "[input]\nlog = m\xc3\xa4p.rawlog\n";
  expectRefused(runDpslam({"run", cfg, "--out", (dir / "out").string()}, dir),
                {"m\xc3\xa4p.rawlog: no such file"});
  // A 100 kB value is cut, saying how long the message was.
  const Result big = runDpslam(
      shortRun(dir / "out", {"--set", "filter.particles=" + std::string(100000, 'a')}), dir);
  expectRefused(big, {"[filter] particles: ", " bytes in all)"});
  EXPECT_LT(big.err.size(), 2200u);
  fs::remove_all(dir);
}

TEST(HostileInput, RunAndRbpfRefuseAFolderAnotherProcessHoldsLocked) {
  // The lock is the folder's .dpslam.lock, held here as a running writer would hold it.
  const fs::path dir = tempDir("held_lock");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  const int fd = ::open((out / ".dpslam.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string says = out.string() + ": another dpslam run is writing into this folder";
  expectRefused(runDpslam(shortRun(out, {}), dir), {says});
  const std::string cfg = (dir / "rbpf.ini").string();
  std::ofstream(cfg) << "[input]\nlog = " << kSource << "/datasets/track/track.rawlog\n"
                     << "max_steps = 5\n[rbpf]\nmrpt_config = "
                     << "/usr/share/mrpt/config_files/rbpf-slam/gridmapping_optimal_sampling.ini\n"
                     << "[motion]\nmodel = thrun\n";
  expectRefused(runDpslam({"rbpf", cfg, "--out", out.string()}, dir), {says});
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  ::close(fd);  // released: both run
  EXPECT_EQ(runDpslam({"rbpf", cfg, "--out", out.string()}, dir).code, 0);
  EXPECT_EQ(runDpslam(shortRun(out, {}), dir).code, 0);
  fs::remove_all(dir);
}

// --- MRPT's side: its keys checked as ours, its memory bounded ---------------------------------

const std::string kCompareTrack = kSource + "/config/compare-track.ini";

/// `dpslam COMMAND compare-track.ini` with `set` (one --set) on a short slice into dir/out.
std::vector<std::string> trackWith(const std::string& command, const fs::path& dir,
                                   const std::string& set) {
  return {command, kCompareTrack,       "--set", "input.max_steps=5",   "--set", set,
          "--set", "rbpf.progress=off", "--out", (dir / "out").string()};
}

TEST(HostileInput, MrptParticleCountsAreCheckedLikeOurs) {
  // MRPT reads sampleSize with atoi into an unsigned: -3 was four billion particles (gigabytes
  // in seconds), 1e12 one particle, abc zero ("must be >= 1").
  const fs::path dir = tempDir("mrpt_sample_size");
  const std::string at = "--set MappingApplication.sampleSize=";
  for (const char* command : {"rbpf", "compare"}) {
    expectRefused(runDpslam(trackWith(command, dir, "MappingApplication.sampleSize=-3"), dir),
                  {at + "-3 [MappingApplication] sampleSize: '-3' must be >= 1"});
    expectRefused(runDpslam(trackWith(command, dir, "MappingApplication.sampleSize=1e12"), dir),
                  {at + "1e12 [MappingApplication] sampleSize: '1e12' is not an integer"});
    expectRefused(runDpslam(trackWith(command, dir, "MappingApplication.sampleSize=abc"), dir),
                  {at + "abc [MappingApplication] sampleSize: 'abc' is not an integer"});
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

TEST(HostileInput, MisspelledMrptKeyIsAnErrorNamingIt) {
  const fs::path dir = tempDir("mrpt_misspelled");
  expectRefused(runDpslam(trackWith("rbpf", dir, "MappingApplication.smapleSize=10"), dir),
                {"--set MappingApplication.smapleSize=10 [MappingApplication] smapleSize: "
                 "unknown key"});
  fs::remove_all(dir);
}

TEST(HostileInput, MrptParticlesBeyondTheMemoryLimitAreRefusedBeforeTheRun) {
  // 10^6 particles, each with its own 180 x 140-cell grid: 48 GB before any step.
  const fs::path dir = tempDir("mrpt_memory");
  std::vector<std::string> args = trackWith("rbpf", dir, "MappingApplication.sampleSize=1000000");
  args.insert(args.end(), {"--set", "limits.max_memory_mb=500"});
  expectRefused(runDpslam(args, dir),
                {"sampleSize: 1000000 particles", "more than [limits] max_memory_mb = 500 MB"});
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

TEST(HostileInput, RbpfStopsOnceItsMemoryExceedsTheLimit) {
  // A limit below what the helper program needs idle: the first step stops it, naming the key.
  const fs::path dir = tempDir("mrpt_memory_step");
  std::vector<std::string> args = trackWith("rbpf", dir, "MappingApplication.sampleSize=5");
  args.insert(args.end(), {"--set", "limits.max_memory_mb=20"});
  expectRefused(runDpslam(args, dir),
                {"step 0: the run uses ", "more than [limits] max_memory_mb = 20 MB",
                 "stopped after 0 steps, their results are in"});
  // As `dpslam run` at a limit: the outputs of the steps done, sealed as not completed.
  const std::string summary = slurp((dir / "out" / "summary.json").string());
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"status\": \"stopped at a limit\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"steps_completed\": 0"), std::string::npos) << summary;
  for (const char* f :
       {"trajectory.tum", "map.png", "map.gridmap.gz", "map.simplemap", "stats.csv"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  fs::remove_all(dir);
}

TEST(HostileInput, TruncatedMapPngIsOneLineNamingTheFile) {
  const fs::path dir = tempDir("truncated_png");
  const std::string world = kSource + "/datasets/track/track.world.png";
  const std::string bytes = slurp(world);
  ASSERT_GT(bytes.size(), 200u);
  const std::string cut = (dir / "cut.png").string();
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const Result r =
      runDpslam({"eval", "--map", cut, "--gt-map", world, "--resolution", "0.02"}, dir);
  expectRefused(r, {cut + ": not a readable image"});
  EXPECT_EQ(r.err.rfind("dpslam eval: error: " + cut, 0), 0u) << r.err;
  fs::remove_all(dir);
}

}  // namespace
