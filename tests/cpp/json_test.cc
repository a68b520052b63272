#include "util/json.h"

#include <gtest/gtest.h>

#include <clocale>
#include <cstdlib>

namespace hydra::json {
namespace {

TEST(Json, ParsesNestedDocument) {
  Value v;
  ASSERT_TRUE(Parse(R"( {"a": [1, -2.5e1, true, null], "b": {"c": "x\u00e9\n"}} )", &v).ok());
  ASSERT_TRUE(v.is_object());
  const Value* a = v.Find("a");
  ASSERT_NE(a, nullptr);
  ASSERT_EQ(a->items().size(), 4u);
  EXPECT_EQ(a->items()[0].as_number(), 1.0);
  EXPECT_EQ(a->items()[1].as_number(), -25.0);
  EXPECT_TRUE(a->items()[2].as_bool());
  EXPECT_TRUE(a->items()[3].is_null());
  EXPECT_EQ(v.Find("b")->Find("c")->as_string(), "x\xc3\xa9\n");
  EXPECT_EQ(v.Find("missing"), nullptr);
}

TEST(Json, RejectsMalformedInputWithOffset) {
  const char* bad[] = {"",        "{",           "[1,]",  "{\"a\":1,\"a\":2}", "01",
                       "1.",      "\"unterm",    "[1] x", "{\"a\" 1}",         "tru",
                       "\"\\x\"", "\"\\ud800\"", "1e999"};
  for (const char* text : bad) {
    Value v;
    const Status s = Parse(text, &v);
    EXPECT_FALSE(s.ok()) << text;
    EXPECT_NE(s.message().find("bad JSON at byte"), std::string::npos) << s.message();
  }
}

// A host program (a ROS node, a GUI) may set a comma-decimal LC_NUMERIC.
TEST(Json, NumbersIgnoreTheProcessLocale) {
  const char* set = nullptr;
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8"})
    if ((set = std::setlocale(LC_NUMERIC, name)) != nullptr) break;
  if (set == nullptr)
    GTEST_SKIP() << "no comma-decimal locale is installed (scripts/install_deps.sh makes de_DE)";
  ASSERT_STREQ(std::localeconv()->decimal_point, ",");
  ASSERT_EQ(std::strtod("0.3", nullptr), 0.0);  // the hazard: strtod stops at the '.'
  Value v;
  const Status s = Parse(R"({"margin": 0.3, "scale": -1.5e-3, "t": 2.5E2})", &v);
  std::setlocale(LC_NUMERIC, "C");
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(v.Find("margin")->as_number(), 0.3);
  EXPECT_EQ(v.Find("scale")->as_number(), -1.5e-3);
  EXPECT_EQ(v.Find("t")->as_number(), 250.0);
}

TEST(Json, BoundsNestingDepth) {
  std::string deep(100, '[');
  deep += std::string(100, ']');
  Value v;
  const Status s = Parse(deep, &v);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("nesting"), std::string::npos);
}

}  // namespace
}  // namespace hydra::json
