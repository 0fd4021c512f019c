// Json::parse: what dpslam compare/batch read back (summary.json, result.json).

#include "app/Config.h"
#include "app/Json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace dpslam {
namespace {

TEST(JsonParse, RoundTripsWhatDumpWrites) {
  Json j = Json::object();
  j.set("completed", true)
      .set("n", 42)
      .set("neg", -7L)
      .set("big", std::size_t{18446744073709551615u})
      .set("x", 0.1)
      .set("tiny", 5e-324)
      .set("s", "a\"b\\c\n\t/Kümmerle")
      .set("nan", std::nan(""))
      .set("list", Json::array().push(1).push(2.5).push(Json()).push("s"))
      .set("empty", Json::object());
  for (int indent : {0, 2}) {
    const Json p = Json::parse(j.dump(indent), "t");
    EXPECT_EQ(p.dump(0), j.dump(0));
  }
  const Json p = Json::parse(j.dump(), "t");
  EXPECT_TRUE(p.find("completed")->asBool());
  EXPECT_EQ(p.find("n")->type(), Json::Type::UInt);
  EXPECT_EQ(p.find("neg")->type(), Json::Type::Int);
  EXPECT_EQ(p.find("neg")->asDouble(), -7.0);
  EXPECT_EQ(p.find("x")->asDouble(), 0.1);
  EXPECT_EQ(p.find("tiny")->asDouble(), 5e-324);
  EXPECT_TRUE(std::isnan(p.find("nan")->asDouble()));  // null reads as NaN
  EXPECT_EQ(p.find("s")->asString(), "a\"b\\c\n\t/Kümmerle");
  EXPECT_EQ(p.find("list")->size(), 4u);
  EXPECT_EQ(p.find("list")->at(3).asString(), "s");
  EXPECT_EQ(p.keyAt(0), "completed");
}

TEST(JsonParse, EscapesAndNumbers) {
  EXPECT_EQ(Json::parse(R"("\u00e9\ud83d\ude00\/")", "t").asString(), "\xc3\xa9\xf0\x9f\x98\x80/");
  EXPECT_EQ(Json::parse("-0.5e1", "t").asDouble(), -5.0);
  EXPECT_EQ(Json::parse("1E+2", "t").asDouble(), 100.0);
  // Integers beyond 64 bits become doubles.
  EXPECT_EQ(Json::parse("123456789012345678901234", "t").type(), Json::Type::Double);
  EXPECT_EQ(Json::parse("  [ ]  ", "t").size(), 0u);
}

TEST(JsonParse, MalformedInputIsAUserErrorWithTheOffset) {
  for (const char* bad : {"", "{", "{\"a\" 1}", "[1,]", "[1 2]", "tru", "01", "1.", "-", "\"abc",
                          "\"a\nb\"", "{\"a\":1}x", "\"\\q\"", "\"\\ud800\"", "{1:2}"}) {
    try {
      Json::parse(bad, "f.json");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const UserError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("f.json: offset ", 0), 0u) << e.what();
    }
  }
  // A truncated summary.json (a run killed while writing) is an error, not a partial value.
  EXPECT_THROW(Json::parse("{\"completed\": true, \"steps\": 1", "s"), UserError);
}

TEST(JsonParse, AccessorsCheckTheType) {
  const Json j = Json::parse(R"({"a": "x", "b": 1})", "t");
  EXPECT_THROW(j.find("a")->asDouble(), std::logic_error);
  EXPECT_THROW(j.find("b")->asString(), std::logic_error);
  EXPECT_THROW(j.find("b")->asBool(), std::logic_error);
}

}  // namespace
}  // namespace dpslam
