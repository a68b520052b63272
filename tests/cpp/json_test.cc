#include "util/json.h"

#include <gtest/gtest.h>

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
