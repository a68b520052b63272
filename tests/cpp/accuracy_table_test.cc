// The accuracy table stored in a blob's metadata: a valid document parses
// and prints; a bad one is an error naming the field.
#include "app/accuracy_table.h"

#include <gtest/gtest.h>

#include <string>

namespace hydra::tools {
namespace {

const char kGood[] = R"({"format": "hydra-accuracy", "episode": "ep.npz", "ticks": 30,
  "safety": 2.0, "precision": {"stem": "f32", "layer4": "int8", "lstm": "f16"},
  "max_abs_error": {"action": 0.0095, "gmm_logits": 0.0058},
  "bounds": {"action": 0.01},
  "decisions": {"gmm_component": {"ticks": 30, "kept": 30, "smallest_reference_margin": 0.018,
                                  "smallest_margin_tick": 26, "smallest_headroom": 6.85}},
  "tick_ms": {"blob": 36.6, "f32": 39.7}, "candidates": 14})";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

std::string Error(const std::string& json) {
  AccuracyTable t;
  const Status s = AccuracyTable::FromJson(json, &t);
  EXPECT_FALSE(s.ok());
  return s.message();
}

TEST(AccuracyTable, ParsesAndPrintsEveryPart) {
  AccuracyTable t;
  const Status s = AccuracyTable::FromJson(kGood, &t);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(t.ticks, 30);
  ASSERT_EQ(t.precision.size(), 3u);
  EXPECT_EQ(t.precision[1], (std::pair<std::string, std::string>{"layer4", "int8"}));
  ASSERT_EQ(t.decisions.size(), 1u);
  EXPECT_EQ(t.decisions[0].smallest_margin_tick, 26);
  const std::string text = t.Format();
  EXPECT_NE(text.find("precision: stem=f32 layer4=int8 lstm=f16"), std::string::npos) << text;
  EXPECT_NE(text.find("action       max abs error  9.500e-03  bound 1.0e-02"), std::string::npos)
      << text;
  EXPECT_NE(text.find("gmm_component kept on 30/30 ticks, smallest reference margin 0.018 (tick "
                      "26), headroom 6.85 (needs 2)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("tick 36.60 ms vs fp32 39.70 ms (measured at export, 1 thread)"),
            std::string::npos)
      << text;  // a table without "threads" was timed on one
  ASSERT_TRUE(
      AccuracyTable::FromJson(Replace(kGood, "\"f32\": 39.7", "\"f32\": 39.7, \"threads\": 2"), &t)
          .ok());
  EXPECT_EQ(t.threads, 2);
  EXPECT_NE(t.Format().find("(measured at export, 2 threads)"), std::string::npos);
}

TEST(AccuracyTable, HeldOutTicksAndTheDecoupledHeadroom) {
  const std::string decision =
      R"("smallest_headroom": 6.85, "largest_lead_error": 0.002, "decoupled_headroom": 9)";
  const std::string held =
      R"(, "held_out": {"ticks": 10, "episodes": ["ep.npz"], "max_abs_error": {"action": 0.004}, "decisions":
      {"gmm_component": {"ticks": 10, "kept": 10, "smallest_reference_margin": 0.05,
       "smallest_margin_tick": 3, "smallest_headroom": 12.5, "largest_lead_error": 0.001,
       "decoupled_headroom": 50}}}, "candidates": 14})";
  std::string text = Replace(kGood, "\"smallest_headroom\": 6.85", decision);
  text = Replace(Replace(text, ", \"candidates\": 14}", held), "\"safety\": 2.0",
                 "\"safety\": 2.0, \"decoupled_safety\": 1.0");
  AccuracyTable t;
  const Status s = AccuracyTable::FromJson(text, &t);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(t.held_out.ticks, 10);
  ASSERT_EQ(t.held_out.decisions.size(), 1u);
  EXPECT_EQ(t.held_out.decisions[0].decoupled_headroom, 50);
  const std::string out = t.Format();
  EXPECT_NE(out.find("headroom 6.85 (needs 2), decoupled 9 (needs 1; largest lead error 0.002)"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("held out of the search: 10 ticks of ep.npz:\n    action       max abs error "
                     " 4.000e-03\n    gmm_component kept on 10/10 ticks"),
            std::string::npos)
      << out;
  EXPECT_EQ(Error(Replace(text, "\"ticks\": 10, \"episodes\"", "\"ticks\": 0, \"episodes\"")),
            "accuracy table field 'held_out.ticks' must be an integer in [1, 100000000]");
  EXPECT_EQ(Error(Replace(text, "[\"ep.npz\"]", "[]")),
            "accuracy table field 'held_out.episodes' must be a non-empty list of episode names");
  EXPECT_EQ(Error(Replace(text, "\"decoupled_headroom\": 50", "\"decoupled_headroom\": -1")),
            "accuracy table field 'held_out.decisions.gmm_component.decoupled_headroom' must be "
            "a number in [0, 1e+30]");
}

TEST(AccuracyTable, BadFieldsAreNamed) {
  EXPECT_EQ(Error(Replace(kGood, "hydra-accuracy", "hydra-policy")),
            "accuracy table field 'format' is \"hydra-policy\", expected \"hydra-accuracy\"");
  EXPECT_EQ(Error(Replace(kGood, "\"ticks\": 30,\n", "")),
            "accuracy table field 'ticks' is missing");
  EXPECT_EQ(Error(Replace(kGood, "\"action\": 0.0095", "\"action\": -1")),
            "accuracy table field 'max_abs_error.action' must be a non-negative number");
  EXPECT_EQ(Error(Replace(kGood, "\"kept\": 30", "\"kept\": 31")),
            "accuracy table field 'decisions.gmm_component.kept' must be an integer in [0, 30]");
  EXPECT_EQ(Error(Replace(kGood, "\"lstm\": \"f16\"", "\"lstm\": 16")),
            "accuracy table field 'precision.lstm' must be a precision name (1..16 characters)");
  EXPECT_EQ(Error(Replace(kGood, "\"candidates\": 14", "\"candidates\": 14, \"extra\": 1")),
            "accuracy table field 'extra' is not a known field");
  EXPECT_EQ(Error(Replace(kGood, "\"f32\": 39.7", "\"fp32\": 39.7")),
            "accuracy table field 'tick_ms.f32' is missing");
  EXPECT_EQ(Error(Replace(kGood, "\"f32\": 39.7", "\"f32\": 39.7, \"threads\": 0")),
            "accuracy table field 'tick_ms.threads' must be an integer in [1, 64]");
  EXPECT_NE(Error("{\"format\": ").find("accuracy table: "), std::string::npos);
}

}  // namespace
}  // namespace hydra::tools
