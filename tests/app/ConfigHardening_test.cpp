// Config inputs the fuzzer found (tests/fuzz/regressions/config/ holds the original inputs):
// MRPT's config parser preprocesses the text (${...}, $env{...}, @define, $eval{...}, '\'
// line continuations, '\r' as a line break) in ways a line-by-line validation does not see.
// Each must be a one-line UserError naming the file (and line or key), never another
// exception, a hang, or a config whose effective copy (config.ini) reads differently.

#include "app/Config.h"
#include "app/RunSupport.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using dpslam::Config;
using dpslam::UserError;

std::string errorOf(const std::string& text) {
  try {
    Config c = Config::fromText(text, "cfg.ini");
    dpslam::validateRunConfig(c, "cfg.ini");
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

void expectError(const std::string& text, const std::string& expect) {
  const std::string e = errorOf(text);
  EXPECT_NE(e.find(expect), std::string::npos) << "error: " << e;
  EXPECT_EQ(e.rfind("cfg.ini", 0), 0u) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(ConfigHardening, EffectiveNumbersAreShortAndReadBackExactly) {
  // config.ini holds every value read; each number as the shortest text that reads back as
  // the same double (0.1, not 0.10000000000000001), so a run of config.ini is the same run.
  Config c = Config::fromText("[s]\nx = 0.1\ny = 0.30000000000000004\nz = 1e-7\n", "cfg.ini");
  const double x = c.getDouble("s", "x", 0), y = c.getDouble("s", "y", 0),
               z = c.getDouble("s", "z", 0);
  const double w = c.getDouble("s", "w", 2.5);  // a default, recorded too
  const std::string eff = c.effectiveIni();
  EXPECT_NE(eff.find("x = 0.1\n"), std::string::npos) << eff;
  EXPECT_NE(eff.find("y = 0.30000000000000004\n"), std::string::npos) << eff;
  EXPECT_NE(eff.find("w = 2.5\n"), std::string::npos) << eff;
  Config again = Config::fromText(eff, "config.ini");
  EXPECT_EQ(again.getDouble("s", "x", 0), x);
  EXPECT_EQ(again.getDouble("s", "y", 0), y);
  EXPECT_EQ(again.getDouble("s", "z", 0), z);
  EXPECT_EQ(again.getDouble("s", "w", 0), w);
  EXPECT_NE(y, 0.3);  // the test would not tell a rounded y apart otherwise
}

TEST(ConfigHardening, UnclosedEnvInACommentIsAUserErrorWithItsLine) {
  // Found by fuzz_config: MRPT threw std::runtime_error ("Line 3: Expected closing `}`") from
  // setContent, which escaped as a non-UserError without the file name.
  expectError("[input]\nlog = a.rawlog\n; a comment $env{ never closed\n",
              "cfg.ini:3: Expected closing `}`");
}

TEST(ConfigHardening, UnknownVariableIsAUserError) {
  // MRPT's multi-line "==== MRPT exception ====" text, turned into one line.
  expectError("[input]\nlog = ${nothing}\n", "cfg.ini:2: Unknown variable `${nothing}`");
}

TEST(ConfigHardening, UnclosedEnvAtTheEndOfTheFileIsRefused) {
  // Found by fuzz_config: MRPT leaves "$env{" unexpanded at the very end of the text; the
  // effective config, written with a final newline, then failed to parse.
  expectError("[input]\nlog = /data/$env{", "[input] log");
  expectError("[input]\nlog = /data/$env{", "unexpanded");
}

TEST(ConfigHardening, EvalExpressionsAreRefused) {
  // $eval{} is a whole expression language (loops included): a config could hang the program.
  expectError("[filter]\nparticles = $eval{ 3 * 4 }\n", "cfg.ini:2: $eval{...} expressions");
  expectError("[input]\n; even in a comment $eval{1}\nlog = x\n", "cfg.ini:2: $eval");
}

TEST(ConfigHardening, CarriageReturnInsideALineIsRefused) {
  // Found by fuzz_config: "[filter\r]" made MRPT read a section "filter\r]\nparticles", and the
  // unknown-key error then spanned two lines.
  expectError("[input]\nlog = x\n[filter\r]\nparticles = 5\n", "cfg.ini:3: control character");
  // A CRLF file is fine.
  EXPECT_EQ(errorOf("[input]\r\nlog = x\r\n[filter]\r\nparticles = 5\r\n"), "");
}

TEST(ConfigHardening, DefineInsideAHeaderIsRefused) {
  // Found by fuzz_config: "[fi@definelter]" made MRPT read other sections and keys than written.
  expectError("[input]\nlog = x\n[fi@definelter]\nparticles = 5\n", "not written as such");
}

TEST(ConfigHardening, BackslashAtTheEndOfALineIsRefused) {
  // Found by fuzz_config: MRPT joins a line ending in '\' with the next, swallowing a key.
  expectError("[input]\nlog = x\\\nmax_steps = 3\n", "cfg.ini:2: a line may not end in '\\'");
}

TEST(ConfigHardening, ValueEndingInABackslashBeforeACommentIsRefused) {
  // Found by fuzz_config: the line ends in a comment, so MRPT reads the value "x \\"; the
  // effective config then wrote "log = x \\" as the end of a line, which it refused to read back.
  expectError("[input]\nlog = x \\   ; a comment\n", "[input] log: 'x \\' may not end in '\\'");
  // Likewise from --set.
  Config c = Config::fromText("[input]\nlog = x\n", "cfg.ini");
  c.applyOverride("input.log=y\\");
  try {
    dpslam::validateRunConfig(c, "cfg.ini");
    ADD_FAILURE() << "accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("may not end in"), std::string::npos) << e.what();
  }
}

TEST(ConfigHardening, SetValueWithAnEvalExpressionIsRefused) {
  // regressions/set/eval-expression-in-a-value (found by CI's fuzz run, 2026-12-24): a
  // `$eval{` in a --set value was accepted and written into the effective config.ini, which
  // fromText then refused (as it refuses $eval{...} in any config file).
  Config c = Config::fromText("[input]\nlog = x\n", "cfg.ini");
  try {
    c.applyOverride("input.log=urlresample_e$eval{1+1}");
    ADD_FAILURE() << "accepted";
  } catch (const UserError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("--set '", 0), 0u) << m;
    EXPECT_NE(m.find("$eval{...} expressions are not supported"), std::string::npos) << m;
  }
  EXPECT_EQ(c.getString("input", "log", ""), "x");
}

TEST(ConfigHardening, SetValueWithAControlCharacterIsRefused) {
  // `--set $'output.dir=x\n[filter]\nparticles = 77'` was accepted, and the effective
  // config.ini then held a second [filter] particles (refused when run again: given twice);
  // a '\r' there is refused by fromText. A value is one line, as in a config file.
  for (const std::string& bad :
       std::vector<std::string>{"output.dir=x\n[filter]\nparticles = 77", "output.dir=a\rb",
                                std::string("input.log=a\0b", 13), "filter.seed=1\x1b"}) {
    Config c = Config::fromText("[input]\nlog = x\n", "cfg.ini");
    try {
      c.applyOverride(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const UserError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind("--set '", 0), 0u) << m;
      EXPECT_NE(m.find("control character"), std::string::npos) << m;
      EXPECT_EQ(m.find_first_of(std::string("\n\r\0\x1b", 4)), std::string::npos) << m;
    }
  }
  // A tab is kept, as in a config file.
  Config c = Config::fromText("[input]\nlog = x\n", "cfg.ini");
  c.applyOverride("output.dir=a\tb");
  EXPECT_EQ(c.getString("output", "dir", ""), "a\tb");
}

TEST(ConfigHardening, LongAndBinaryLinesAreQuotedShortOnOneLine) {
  const std::string e = errorOf("[input]\n" + std::string(500, 'x') + "\n");
  EXPECT_LT(e.size(), 200u) << e;
  EXPECT_NE(e.find("cfg.ini:2: expected 'key = value'"), std::string::npos) << e;
}

}  // namespace
