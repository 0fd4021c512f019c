#include "app/Json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

namespace dpslam {
namespace {

TEST(Json, ScalarsAndEmptyContainers) {
  EXPECT_EQ(Json().dump(0), "null");
  EXPECT_EQ(Json(true).dump(0), "true");
  EXPECT_EQ(Json(false).dump(0), "false");
  EXPECT_EQ(Json(42).dump(0), "42");
  EXPECT_EQ(Json(-7L).dump(0), "-7");
  EXPECT_EQ(Json(std::size_t{18446744073709551615u}).dump(0), "18446744073709551615");
  EXPECT_EQ(Json(int64_t{-9223372036854775807LL - 1}).dump(0), "-9223372036854775808");
  EXPECT_EQ(Json::object().dump(0), "{}");
  EXPECT_EQ(Json::array().dump(0), "[]");
  EXPECT_EQ(Json::object().dump(2), "{}\n");
}

TEST(Json, DoublesRoundTripWithFullPrecision) {
  for (const double v : {0.1, 1.0 / 3.0, 976052857.33753, 1e-300, -2.5e300, 0.0331, 5e-324,
                         std::numeric_limits<double>::max()}) {
    const std::string s = Json::number(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
  EXPECT_EQ(Json::number(0.1), "0.1");
  EXPECT_EQ(Json::number(2.0), "2");
  EXPECT_EQ(Json::number(0.0), "0");
  EXPECT_EQ(Json(1.5).dump(0), "1.5");
}

TEST(Json, NonFiniteNumbersBecomeNull) {
  EXPECT_EQ(Json(std::nan("")).dump(0), "null");
  EXPECT_EQ(Json(std::numeric_limits<double>::infinity()).dump(0), "null");
  EXPECT_EQ(Json(-std::numeric_limits<double>::infinity()).dump(0), "null");
}

TEST(Json, StringsAreEscaped) {
  EXPECT_EQ(Json("plain").dump(0), "\"plain\"");
  EXPECT_EQ(Json("a\"b\\c").dump(0), R"("a\"b\\c")");
  EXPECT_EQ(Json("l1\nl2\tx\r\b\f").dump(0), R"("l1\nl2\tx\r\b\f")");
  EXPECT_EQ(Json(std::string("\x01\x1f", 2)).dump(0), R"("\u0001\u001f")");
  EXPECT_EQ(Json(std::string("nul\0x", 5)).dump(0), R"("nul\u0000x")");
  EXPECT_EQ(Json("Kümmerle").dump(0), "\"Kümmerle\"");  // UTF-8 passes through
  EXPECT_EQ(Json::quote("/"), "\"/\"");
}

TEST(Json, ObjectsKeepInsertionOrderAndReplaceInPlace) {
  Json j = Json::object();
  j.set("b", 1).set("a", "x").set("b", 2);
  EXPECT_EQ(j.dump(0), R"({"b":2,"a":"x"})");
  j["c"]["d"] = Json::array().push(1).push(2.5).push(Json()).push("s");
  EXPECT_EQ(j.dump(0), R"({"b":2,"a":"x","c":{"d":[1,2.5,null,"s"]}})");
  ASSERT_NE(j.find("c"), nullptr);
  EXPECT_TRUE(j.find("c")->isObject());
  EXPECT_EQ(j.find("zz"), nullptr);
  EXPECT_EQ(j.size(), 3u);
}

TEST(Json, PrettyPrint) {
  Json j = Json::object();
  j.set("n", 1).set("list", Json::array(std::vector<double>{1, 2})).set("e", Json::array());
  EXPECT_EQ(j.dump(2),
            "{\n"
            "  \"n\": 1,\n"
            "  \"list\": [\n"
            "    1,\n"
            "    2\n"
            "  ],\n"
            "  \"e\": []\n"
            "}\n");
}

TEST(Json, TypeMisuseThrows) {
  Json a = Json::array();
  EXPECT_THROW(a.set("k", 1), std::logic_error);
  Json o = Json::object();
  EXPECT_THROW(o.push(1), std::logic_error);
  Json s("x");
  EXPECT_THROW(s["k"], std::logic_error);
  Json n;  // null turns into what is asked of it
  n.push(1);
  EXPECT_TRUE(n.isArray());
}

TEST(Json, NumberAtReadsOnlyNumbers) {
  Json j = Json::object();
  j.set("i", -3).set("u", std::size_t{7}).set("d", 0.25).set("s", "1").set("b", true);
  EXPECT_EQ(j.numberAt("i"), -3.0);
  EXPECT_EQ(j.numberAt("u"), 7.0);
  EXPECT_EQ(j.numberAt("d"), 0.25);
  EXPECT_TRUE(std::isnan(j.numberAt("s")));
  EXPECT_TRUE(std::isnan(j.numberAt("b")));
  EXPECT_TRUE(std::isnan(j.numberAt("missing")));
}

}  // namespace
}  // namespace dpslam
