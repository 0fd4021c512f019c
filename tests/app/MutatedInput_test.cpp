// Random byte mutations of every kind of input the real binary reads: MRPT rawlogs (plain and
// gzipped), CARMEN logs (plain and gzipped), DP-SLAM 0.1.1 logs, INI configs, and dpslam eval's
// TUM trajectories, relations files and map PNGs. Each kind starts from a small slice of a
// bundled file; every case applies a few seeded mutations (bit flips, bytes set to values that
// break parsers, insertions, deletions, truncations, duplicated chunks, numbers and length
// fields replaced by extreme ones) and runs `dpslam run` or `dpslam eval` on the result.
//
// The property, whatever the bytes: the run ends within kTimeoutS and within a memory bound,
// and either exits 0 with a complete result (summary.json "completed", every output present),
// or exits 1 with exactly one line on stderr naming the file, leaving no temporary or partial
// file (an output folder it began holds a summary.json saying why the run did not complete;
// dpslam eval leaves no --json file).
//
// Reproducing: every case prints its seed and mutations when it fails, and its input and
// stderr are kept under the printed folder. DPSLAM_MUTATION_SEED=S changes the base seed
// (default 1), DPSLAM_MUTATION_CASES=N the number of cases per kind (longer campaigns), and
// DPSLAM_MUTATION_VERBOSE=1 prints every case's mutations and outcome, DPSLAM_MUTATION_KEEP=1
// keeps every case's folder.

#include "app/FileUtil.h"
#include "app/GzOutput.h"
#include "app/TrajectoryIO.h"
#include "tests/app/BoundedRun.h"
#include "tests/app/Sanitized.h"
#include "tests/app/TestFiles.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/serialization/CArchive.h>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;

using dpslam::test::kAsan;
using dpslam::test::slurp;

/// A case's run is short (a few steps, five particles): one still running after this hangs.
/// It catches hangs; it is not a speed assertion (a case takes well under a second).
constexpr double kTimeoutS = 30;
/// Address space of the child (not under AddressSanitizer, which reserves terabytes).
constexpr rlim_t kAddressSpaceBytes = rlim_t{1} << 30;
/// The child's peak resident memory must stay below this (checked under AddressSanitizer too).
constexpr long kMaxResidentKb = 768L << 10;
/// The runs' own memory limit, below the address-space limit: a run that needs more stops with
/// its error instead of meeting the rlimit.
const std::string kRunMemoryLimit = "limits.max_memory_mb=512";

/// Cases per kind: fewer under AddressSanitizer, where a run is several times slower.
int casesPerKind() {
  if (const char* n = std::getenv("DPSLAM_MUTATION_CASES")) return std::max(1, std::atoi(n));
  return kAsan ? 6 : 24;
}

std::uint64_t baseSeed() {
  if (const char* s = std::getenv("DPSLAM_MUTATION_SEED")) return std::strtoull(s, nullptr, 10);
  return 1;
}

// --- The child -------------------------------------------------------------------------------

using Result = dpslam::test::BoundedResult;

/// Runs `dpslam ARGS` in `dir`, stderr to dir/stderr.txt, under kAddressSpaceBytes; killed
/// after kTimeoutS.
Result runDpslam(const std::vector<std::string>& args, const fs::path& dir) {
  return dpslam::test::runBounded(args, dir, kTimeoutS, kAddressSpaceBytes,
                                  std::chrono::milliseconds(5));
}

// --- Mutations -------------------------------------------------------------------------------

/// splitmix64: the same sequence on every platform and standard library (std::mt19937 is, but
/// the std distributions are not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, n) (n > 0).
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }

 private:
  std::uint64_t s_;
};

/// FNV-1a of `s`: a kind's seed from its name, the same everywhere (std::hash is not).
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return h;
}

/// Bytes that break parsers: NUL, line ends, separators, signs, digits, high bytes.
const char kHostileBytes[] = {'\0', '\n', '\r', ' ', '\t', '-', '+', '.',  'e',    '0',
                              '9',  '#',  '[',  ']', '=',  ';', '$', '\\', '\x7f', '\xff'};
/// Numbers that break readers of text: beyond float and double, denormals, NaN, huge counts.
const char* const kHostileNumbers[] = {"1e39", "1e308", "-1e308",     "1e-320",
                                       "nan",  "inf",   "-inf",       "-1",
                                       "0",    "-0",    "4294967296", "99999999999999999999",
                                       "0x10", "1e9"};
/// 32-bit values that break length fields of binary formats (little-endian, as MRPT writes).
const std::uint32_t kHostileLengths[] = {0u,          1u,          0x7fffffffu, 0x80000000u,
                                         0xffffffffu, 0x00010000u, 0x01000000u, 0xf0000000u};

/// The field (run of non-blanks) at or after `at`: [begin, end).
std::pair<std::size_t, std::size_t> fieldAt(const std::string& bytes, std::size_t at) {
  std::size_t b = bytes.find_first_not_of(" \t\n", bytes.find_first_of(" \t\n", at));
  if (b == std::string::npos) b = at;
  return {b, std::min(bytes.find_first_of(" \t\n", b), bytes.size())};
}

/// One mutation of the bytes (bit flips, hostile bytes, insertions, deletions, a truncation,
/// a duplicated chunk), logged in `log`.
void mutateBytes(std::string& bytes, Rng& rng, std::ostringstream& log) {
  const std::size_t at = rng.below(bytes.size());
  switch (rng.below(6)) {
    case 0: {  // flip a bit of a few bytes nearby
      const std::size_t k = 1 + rng.below(4);
      for (std::size_t j = 0; j < k && at + j < bytes.size(); ++j)
        bytes[at + j] = static_cast<char>(bytes[at + j] ^ (1 << rng.below(8)));
      log << "flip " << k << " bytes at " << at << "; ";
      break;
    }
    case 1: {
      const char c = kHostileBytes[rng.below(sizeof kHostileBytes)];
      bytes[at] = c;
      log << "set byte " << at << " to " << static_cast<int>(static_cast<unsigned char>(c)) << "; ";
      break;
    }
    case 2: {
      const std::size_t k = 1 + rng.below(16);
      std::string ins;
      for (std::size_t j = 0; j < k; ++j)
        ins += rng.below(2) ? static_cast<char>(rng.below(256))
                            : kHostileBytes[rng.below(sizeof kHostileBytes)];
      bytes.insert(at, ins);
      log << "insert " << k << " bytes at " << at << "; ";
      break;
    }
    case 3: {
      const std::size_t k = std::min(1 + rng.below(64), bytes.size() - at);
      bytes.erase(at, k);
      log << "delete " << k << " bytes at " << at << "; ";
      break;
    }
    case 4:
      bytes.resize(at);
      log << "truncate to " << at << " bytes; ";
      break;
    default: {  // a chunk repeated elsewhere (a record twice, a header in the middle)
      const std::size_t from = rng.below(bytes.size());
      const std::size_t k = std::min(1 + rng.below(512), bytes.size() - from);
      bytes.insert(at, bytes.substr(from, k));
      log << "copy " << k << " bytes from " << from << " to " << at << "; ";
      break;
    }
  }
}

/// One mutation of a value of a text format (the field count stays, so the damage reaches
/// past the syntax checks): a field replaced by a hostile number, a digit changed, a sign
/// added, a field's digits repeated.
void mutateTextValue(std::string& bytes, Rng& rng, std::ostringstream& log) {
  const auto [b, e] = fieldAt(bytes, rng.below(bytes.size()));
  switch (rng.below(4)) {
    case 0: {
      const std::string num = kHostileNumbers[rng.below(std::size(kHostileNumbers))];
      bytes.replace(b, e - b, num);
      log << "field at " << b << " := " << num << "; ";
      break;
    }
    case 1: {
      std::vector<std::size_t> digits;
      for (std::size_t i = b; i < e; ++i)
        if (bytes[i] >= '0' && bytes[i] <= '9') digits.push_back(i);
      if (digits.empty()) break;
      const std::size_t i = digits[rng.below(digits.size())];
      bytes[i] = static_cast<char>('0' + rng.below(10));
      log << "digit at " << i << " := " << bytes[i] << "; ";
      break;
    }
    case 2:
      bytes.insert(b, 1, '-');
      log << "minus before the field at " << b << "; ";
      break;
    default: {  // the digits before the point repeated: 2.5 -> 2222.5
      std::size_t k = b;
      while (k < e && bytes[k] >= '0' && bytes[k] <= '9') ++k;
      if (k == b) break;
      const std::string rep = bytes.substr(b, k - b);
      const std::size_t times = 1 + rng.below(8);
      for (std::size_t t = 0; t < times; ++t) bytes.insert(b, rep);
      log << "digits of the field at " << b << " repeated " << times << " times; ";
      break;
    }
  }
}

/// Applies 1-3 random mutations to `bytes`: for a text format half of them to values, else
/// some to 32-bit fields (MRPT's lengths and counts are little-endian uint32). Says what it did
/// in `what`.
std::string mutate(std::string bytes, Rng& rng, bool text, std::string& what) {
  std::ostringstream log;
  const int n = 1 + static_cast<int>(rng.below(3));
  for (int i = 0; i < n && !bytes.empty(); ++i) {
    if (text && rng.below(2) == 0) {
      mutateTextValue(bytes, rng, log);
    } else if (!text && rng.below(4) == 0) {
      const std::size_t at = rng.below(bytes.size());
      const std::uint32_t v = kHostileLengths[rng.below(std::size(kHostileLengths))];
      for (std::size_t j = 0; j < 4 && at + j < bytes.size(); ++j)
        bytes[at + j] = static_cast<char>((v >> (8 * j)) & 0xff);
      log << "uint32 at " << at << " := " << v << "; ";
    } else {
      mutateBytes(bytes, rng, log);
    }
  }
  what = log.str();
  return bytes;
}

/// CRC-32 of PNG chunks (ISO 3309, as zlib's crc32).
std::uint32_t crc32(const char* data, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= static_cast<unsigned char>(data[i]);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

/// `png` with the CRC of every chunk recomputed (as far as the chunk lengths still describe
/// the file), so that libpng's checksums let a mutation through to the decoder.
std::string withPngCrcsFixed(std::string png) {
  const auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(png[at + k]);
    return v;
  };
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::size_t len = be32(at);
    if (len > png.size() - at - 12) break;
    const std::uint32_t crc = crc32(png.data() + at + 4, len + 4);
    for (int k = 0; k < 4; ++k)
      png[at + 8 + len + k] = static_cast<char>((crc >> (8 * (3 - k))) & 0xff);
    at += len + 12;
  }
  return png;
}

// --- Slices of the bundled inputs ------------------------------------------------------------

/// The decompressed bytes of a plain or gzipped file.
std::string decompressed(const std::string& path) {
  dpslam::InputFile in(path);
  std::string bytes;
  char buf[1 << 16];
  while (const std::size_t n = in.read(buf, sizeof buf)) bytes.append(buf, n);
  return bytes;
}

/// The (decompressed) bytes of the first `objects` serialized objects of a rawlog.
std::string rawlogHead(const std::string& path, int objects) {
  mrpt::io::CFileGZInputStream f(path);
  auto a = mrpt::serialization::archiveFrom(f);
  for (int i = 0; i < objects; ++i) a.ReadObject();
  return decompressed(path).substr(0, f.getPosition());
}

/// The first `n` lines of a text file.
std::string headLines(const std::string& path, int n) {
  std::istringstream in(decompressed(path));
  std::string line, out;
  for (int i = 0; i < n && std::getline(in, line); ++i) out += line + "\n";
  return out;
}

void writeBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

void writeGz(const fs::path& p, const std::string& bytes) {
  dpslam::writeMrptGz(p.string(), "test input", [&](mrpt::serialization::CArchive& a) {
    a.WriteBuffer(bytes.data(), bytes.size());
  });
}

// --- Kinds and their property ----------------------------------------------------------------

/// One kind of input: the file the mutations are written to (its name gives the format where
/// the extension matters), and the command that reads it.
struct Kind {
  std::string name;
  std::string file_name;    ///< name of the mutated file in the case's folder
  std::string base;         ///< the unmutated bytes, as written to the file
  bool text = false;        ///< numbers are replaced (else 32-bit length fields)
  bool gzip_after = false;  ///< the mutated bytes are gzipped before they are written
  bool png_crcs = false;    ///< the mutated PNG's chunk CRCs are recomputed
  /// A file (name, bytes) written unmutated beside the input, which the input names; an error
  /// may name a path in the case's folder instead of the input.
  std::pair<std::string, std::string> beside;
  bool eval = false;  ///< dpslam eval (else dpslam run)
  /// The arguments, given the mutated file, the output folder (run) or JSON file (eval).
  std::function<std::vector<std::string>(const std::string& input, const std::string& out)> args;
};

/// The files of a completed `dpslam run` (app/RunOutputs.cpp's list).
const char* const kRunOutputs[] = {"trajectory.tum", "trajectory_filtered.tum",
                                   "map.png",        "map_path.png",
                                   "map.gridmap.gz", "map.simplemap",
                                   "map.pgm",        "map.yaml",
                                   "map.bt",         "stats.csv",
                                   "summary.json",   "config.ini"};

/// No file of `dir` (recursively) is a temporary ".NAME.tmpPID".
void expectNoTemporaries(const fs::path& dir) {
  if (!fs::exists(dir)) return;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << "temporary file left: " << e.path();
  }
}

/// A finished JSON object (not cut off).
void expectWholeJson(const fs::path& p) {
  const std::string s = slurp(p);
  ASSERT_FALSE(s.empty()) << p;
  EXPECT_EQ(s.front(), '{') << p;
  EXPECT_EQ(s[s.find_last_not_of('\n')], '}') << p << ": " << s;
}

/// Checks the property for one run of `kind` on `input` (see the top of the file).
void expectCompleteOrOneLineError(const Kind& kind, const Result& r, const std::string& input,
                                  const fs::path& out) {
  ASSERT_FALSE(r.timed_out) << "still running after " << kTimeoutS << " s (hangs): " << r.err;
  EXPECT_LT(r.max_resident_kb, kMaxResidentKb) << r.err;
  ASSERT_TRUE(r.exited) << "killed by signal " << r.code << ": " << r.err;
  const std::string command = kind.eval ? "eval" : "run";
  if (r.code == 0) {
    if (kind.eval) {
      expectWholeJson(out);
    } else {
      for (const char* f : kRunOutputs) EXPECT_TRUE(fs::exists(out / f)) << "missing " << f;
      const std::string summary = slurp(out / "summary.json");
      EXPECT_NE(summary.find("\"status\": \"completed\""), std::string::npos) << summary;
      expectWholeJson(out / "summary.json");
      EXPECT_NO_THROW(dpslam::readTum((out / "trajectory.tum").string()));
    }
  } else {
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(r.lines(), 1) << r.err;
    EXPECT_EQ(r.err.rfind("dpslam " + command + ": error: ", 0), 0u) << r.err;
    const bool names_input = r.err.find(input) != std::string::npos;
    const bool names_beside =
        !kind.beside.first.empty() &&
        r.err.find(fs::path(input).parent_path().string() + "/") != std::string::npos;
    EXPECT_TRUE(names_input || names_beside) << "the error does not name " << input;
    // In its own words: none of MRPT's deserialiser's internal texts (a rawlog's errors).
    for (const char* mrpt :
         {"bug in the deserialization", "Exception while parsing", "Original exception",
          "Call stack backtrace", "streaming header", "which is not registered", "MRPT exception",
          "Cannot read object", "end-flag missing"})
      EXPECT_EQ(r.err.find(mrpt), std::string::npos) << "MRPT's wording: " << r.err;
    if (kind.eval) {
      EXPECT_FALSE(fs::exists(out)) << "an eval that failed wrote " << out;
    } else if (fs::exists(out)) {
      // The run began its outputs: summary.json says why it did not complete.
      const std::string summary = slurp(out / "summary.json");
      EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
      EXPECT_EQ(summary.find("\"status\": \"running\""), std::string::npos) << summary;
      expectWholeJson(out / "summary.json");
    }
  }
  expectNoTemporaries(out.parent_path());
}

/// Runs casesPerKind() mutations of `kind`. A failing case prints its seed and mutations and
/// keeps its folder (input, stderr, outputs); the others are removed.
void checkKind(const Kind& kind) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_mutated_", kind.name);
  const std::uint64_t seed = baseSeed();
  const int cases = casesPerKind();
  const bool keep = std::getenv("DPSLAM_MUTATION_KEEP") != nullptr;
  // The unmutated slice must complete: else the mutations test nothing.
  {
    const fs::path c = dir / "unmutated";
    fs::create_directories(c);
    const fs::path input = c / kind.file_name;
    kind.gzip_after ? writeGz(input, kind.base) : writeBytes(input, kind.base);
    if (!kind.beside.first.empty()) writeBytes(c / kind.beside.first, kind.beside.second);
    const fs::path out = c / (kind.eval ? "eval.json" : "out");
    const Result r = runDpslam(kind.args(input.string(), out.string()), c);
    ASSERT_EQ(r.code, 0) << kind.name << ": the unmutated input fails: " << r.err;
    fs::remove_all(c);
  }
  double slowest_s = 0, total_s = 0;
  int completed = 0;
  for (int i = 0; i < cases; ++i) {
    Rng rng(seed * 1000003u + fnv1a(kind.name) + static_cast<unsigned>(i));
    std::string what;
    std::string bytes = mutate(kind.base, rng, kind.text, what);
    if (kind.png_crcs) bytes = withPngCrcsFixed(bytes);
    const fs::path c = dir / ("case" + std::to_string(i));
    fs::create_directories(c);
    const fs::path input = c / kind.file_name;
    kind.gzip_after ? writeGz(input, bytes) : writeBytes(input, bytes);
    if (!kind.beside.first.empty()) writeBytes(c / kind.beside.first, kind.beside.second);
    const fs::path out = c / (kind.eval ? "eval.json" : "out");
    const std::vector<std::string> args = kind.args(input.string(), out.string());
    std::string command = "dpslam";
    for (const auto& a : args) command += " '" + a + "'";
    SCOPED_TRACE(kind.name + " seed " + std::to_string(seed) + " case " + std::to_string(i) + ": " +
                 what + "\n  kept in " + c.string() + "\n  " + command);
    const bool failed_before = ::testing::Test::HasFailure();
    const Result r = runDpslam(args, c);
    expectCompleteOrOneLineError(kind, r, input.string(), out);
    slowest_s = std::max(slowest_s, r.seconds);
    total_s += r.seconds;
    completed += r.code == 0;
    if (std::getenv("DPSLAM_MUTATION_VERBOSE"))
      std::printf("  case %d (%s) exit %d, %.2f s: %s", i, what.c_str(), r.code, r.seconds,
                  r.code == 0 ? "completed\n" : r.err.c_str());
    if (::testing::Test::HasFailure() == failed_before && !keep) fs::remove_all(c);
  }
  std::printf("%s: %d cases (seed %llu), %d completed, %d refused; %.1f s in all, slowest %.2f s\n",
              kind.name.c_str(), cases, static_cast<unsigned long long>(seed), completed,
              cases - completed, total_s, slowest_s);
  if (!::testing::Test::HasFailure() && !keep) fs::remove_all(dir);
}

/// `dpslam run CONFIG` on `log` into `out`, short: few steps, five particles, one thread.
std::vector<std::string> shortRun(const std::string& config, const std::string& log,
                                  const std::string& out, const std::string& max_steps) {
  return {"run",   config,
          "--set", "input.log=" + log,
          "--set", "input.max_steps=" + max_steps,
          "--set", "filter.particles=5",
          "--set", "filter.threads=1",
          "--set", "output.progress=off",
          "--set", kRunMemoryLimit,
          "--out", out};
}

const std::string kTrackRawlog = kSource + "/datasets/track/track.rawlog";
const std::string kOfficeRawlog = kSource + "/datasets/office/office.rawlog";

/// 8 steps of the track (sonar): 16 objects, actions and sensory frames.
Kind trackRawlog() {
  Kind k;
  k.name = "track_rawlog";
  k.file_name = "track.rawlog";
  k.base = rawlogHead(kTrackRawlog, 16);
  k.args = [](const std::string& in, const std::string& out) {
    return shortRun(kSource + "/config/default.ini", in, out, "0");
  };
  return k;
}

TEST(MutatedInput, TrackRawlog) {
  checkKind(trackRawlog());
}

TEST(MutatedInput, TrackRawlogGzipBytes) {
  // The compressed bytes mutated: zlib's checks (and what passes them) as MRPT's reader meets
  // them.
  Kind k = trackRawlog();
  k.name = "track_rawlog_gz_bytes";
  k.file_name = "track.rawlog.gz";
  const fs::path tmp = dpslam::test::scratchDir("dpslam_mutated_", "gz_base");
  writeGz(tmp / "slice.gz", k.base);
  k.base = slurp(tmp / "slice.gz");
  fs::remove_all(tmp);
  checkKind(k);
}

TEST(MutatedInput, TrackRawlogGzipped) {
  // The rawlog's bytes mutated, then gzipped: MRPT's deserialiser behind the gzip reader.
  Kind k = trackRawlog();
  k.name = "track_rawlog_gzipped";
  k.file_name = "track.rawlog";
  k.gzip_after = true;
  checkKind(k);
}

TEST(MutatedInput, OfficeRawlog) {
  // Laser and sonar observations (CObservation2DRangeScan, CObservationRange).
  Kind k;
  k.name = "office_rawlog";
  k.file_name = "office.rawlog";
  k.base = rawlogHead(kOfficeRawlog, 12);
  k.args = [](const std::string& in, const std::string& out) {
    return shortRun(kSource + "/config/office.ini", in, out, "0");
  };
  checkKind(k);
}

Kind carmenLog() {
  Kind k;
  k.name = "carmen";
  k.file_name = "intel.clf";
  k.base = headLines(kSource + "/datasets/fixtures/intel_head.clf", 40);  // 12 FLASER lines
  k.text = true;
  k.args = [](const std::string& in, const std::string& out) {
    return shortRun(kSource + "/config/intel.ini", in, out, "0");
  };
  return k;
}

TEST(MutatedInput, CarmenLog) {
  checkKind(carmenLog());
}

TEST(MutatedInput, CarmenLogGzipped) {
  Kind k = carmenLog();
  k.name = "carmen_gzipped";
  k.file_name = "intel.clf.gz";
  k.gzip_after = true;
  checkKind(k);
}

TEST(MutatedInput, DpslamLog) {
  Kind k;
  k.name = "dpslam_log";
  k.file_name = "loop5.log";
  k.base = headLines(kSource + "/datasets/fixtures/loop5_head.log", 16);  // 8 steps
  k.text = true;
  k.args = [](const std::string& in, const std::string& out) {
    return shortRun(kSource + "/config/loop5.ini", in, out, "0");
  };
  checkKind(k);
}

TEST(MutatedInput, Config) {
  // default.ini with a few steps and five particles written in the file itself, so that the
  // mutations reach every key; its log is a slice of the track beside it in each case's folder
  // (a relative path, as a config's [input] paths are relative to its folder). An error about
  // a log path that a mutation changed names that path (in the case's folder).
  std::string ini = slurp(kSource + "/config/default.ini");
  const auto replaceValue = [&](const std::string& key, const std::string& value) {
    const std::size_t at = ini.find("\n" + key + " = ");
    ASSERT_NE(at, std::string::npos) << key;
    const std::size_t from = at + key.size() + 4;
    ini.replace(from, ini.find_first_of(" \n", from) - from, value);
  };
  replaceValue("log", "track.rawlog");
  replaceValue("max_steps", "8");
  replaceValue("particles", "5");
  replaceValue("threads", "1");
  replaceValue("progress", "off");
  Kind k;
  k.name = "config";
  k.file_name = "config.ini";
  k.base = ini;
  k.beside = {"track.rawlog", rawlogHead(kTrackRawlog, 16)};
  k.text = true;
  k.args = [](const std::string& in, const std::string& out) {
    return std::vector<std::string>{"run", in, "--set", kRunMemoryLimit, "--out", out};
  };
  checkKind(k);
}

// --- dpslam eval's inputs --------------------------------------------------------------------

const std::string kTrackGroundTruth = kSource + "/datasets/track/track.groundtruth.tum";
const std::string kTrackOdometry = kSource + "/datasets/track/track.odometry.tum";
const std::string kTrackWorld = kSource + "/datasets/track/track.world.png";

/// Writes the 200-pose heads of the track's odometry and ground truth once, for eval kinds.
struct EvalFiles {
  fs::path dir = dpslam::test::scratchDir("dpslam_mutated_", "eval_files");
  std::string traj = (dir / "odometry.tum").string();
  std::string gt = (dir / "groundtruth.tum").string();
  EvalFiles() {
    writeBytes(traj, headLines(kTrackOdometry, 200));
    writeBytes(gt, headLines(kTrackGroundTruth, 200));
  }
  ~EvalFiles() { fs::remove_all(dir); }
};

TEST(MutatedInput, EvalTrajectory) {
  const EvalFiles f;
  Kind k;
  k.name = "eval_traj";
  k.file_name = "traj.tum";
  k.base = slurp(f.traj);
  k.text = true;
  k.eval = true;
  k.args = [gt = f.gt](const std::string& in, const std::string& out) {
    return std::vector<std::string>{"eval", "--traj", in, "--gt", gt, "--json", out};
  };
  checkKind(k);
}

TEST(MutatedInput, EvalGroundTruth) {
  const EvalFiles f;
  Kind k;
  k.name = "eval_gt";
  k.file_name = "gt.tum";
  k.base = slurp(f.gt);
  k.text = true;
  k.eval = true;
  k.args = [traj = f.traj](const std::string& in, const std::string& out) {
    return std::vector<std::string>{"eval", "--traj", traj, "--gt", in, "--json", out};
  };
  checkKind(k);
}

TEST(MutatedInput, EvalRelations) {
  // The Intel benchmark relations against the Intel log's odometry.
  Kind k;
  k.name = "eval_relations";
  k.file_name = "intel.relations";
  k.base = headLines(kSource + "/datasets/fixtures/intel/intel.relations", 40);
  k.text = true;
  k.eval = true;
  k.args = [](const std::string& in, const std::string& out) {
    return std::vector<std::string>{
        "eval",
        "--traj",
        kSource + "/datasets/fixtures/intel/intel-flaser-odometry.tum.gz",
        "--relations",
        in,
        "--json",
        out};
  };
  checkKind(k);
}

TEST(MutatedInput, EvalMapPng) {
  Kind k;
  k.name = "eval_map";
  k.file_name = "map.png";
  k.base = slurp(kTrackWorld);
  k.eval = true;
  k.args = [](const std::string& in, const std::string& out) {
    return std::vector<std::string>{"eval",         "--map", in,       "--gt-map", kTrackWorld,
                                    "--resolution", "0.02",  "--json", out};
  };
  checkKind(k);
}

TEST(MutatedInput, EvalMapPngWithValidCrcs) {
  // The chunk checksums recomputed after the mutation: the header's sizes, bit depth and
  // colour type, and the compressed pixels, reach the decoder and the comparison.
  Kind k;
  k.name = "eval_map_crcs";
  k.file_name = "map.png";
  k.base = slurp(kTrackWorld);
  k.png_crcs = true;
  k.eval = true;
  k.args = [](const std::string& in, const std::string& out) {
    return std::vector<std::string>{"eval",         "--map", in,       "--gt-map", kTrackWorld,
                                    "--resolution", "0.02",  "--json", out};
  };
  checkKind(k);
}

TEST(MutatedInput, EvalGroundTruthMapPngWithValidCrcs) {
  Kind k;
  k.name = "eval_gt_map_crcs";
  k.file_name = "world.png";
  k.base = slurp(kTrackWorld);
  k.png_crcs = true;  // as EvalMapPngWithValidCrcs
  k.eval = true;
  k.args = [](const std::string& in, const std::string& out) {
    return std::vector<std::string>{"eval",         "--map", kTrackWorld, "--gt-map", in,
                                    "--resolution", "0.02",  "--json",    out};
  };
  checkKind(k);
}

}  // namespace
