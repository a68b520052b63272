#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "app/parity.h"
#include "app/reference_inputs.h"
#include "fixture_path.h"
#include "hydra/policy.h"
#include "util/alloc_counter.h"

namespace hydra {
namespace {

using hydra::testing::Fixture;

std::unique_ptr<Policy> Load(const std::string& name, PolicyOptions options = {}) {
  std::unique_ptr<Policy> p;
  const Status s = Policy::Load(Fixture(name + ".hblob"), options, &p);
  EXPECT_TRUE(s.ok()) << s.message();
  return p;
}

std::unique_ptr<tools::ReferenceInputs> Inputs(const std::string& name, const Policy& p) {
  std::unique_ptr<tools::ReferenceInputs> r;
  const Status s = tools::ReferenceInputs::Open(Fixture(name + ".href"), p.config(), &r);
  EXPECT_TRUE(s.ok()) << s.message();
  return r;
}

// The counter itself counts, however it is implemented in this build.
TEST(AllocCounter, CountsMallocAndNew) {
  // Called through volatile pointers, so the compiler cannot elide them.
  void* (*volatile allocate)(size_t) = std::malloc;
  void* (*volatile allocate_new)(size_t) = ::operator new;
  hydra::testing::StartCountingAllocations();
  void* a = allocate(24);
  void* b = allocate_new(24);
  const size_t n = hydra::testing::StopCountingAllocations();
  std::free(a);
  ::operator delete(b);
  EXPECT_EQ(n, 2u);
}

class PolicyFixtures : public ::testing::TestWithParam<const char*> {};

TEST_P(PolicyFixtures, StepAllocatesNothingOver100Ticks) {
  for (int threads : {1, 2}) {
    PolicyOptions options;
    options.threads = threads;
    auto policy = Load(GetParam(), options);
    auto ref = Inputs(GetParam(), *policy);
    Observation obs;
    PolicyOutput out;
    StageTimes times;
    ref->Fill(0, &obs);
    ASSERT_TRUE(policy->Step(obs, &out, &times).ok());  // first touch outside the count
    hydra::testing::StartCountingAllocations();
    bool all_ok = true;
    for (int t = 1; t <= 100; ++t) {
      ref->Fill(t % ref->ticks(), &obs);
      all_ok &= policy->Step(obs, &out, &times).ok();
    }
    const size_t allocations = hydra::testing::StopCountingAllocations();
    EXPECT_TRUE(all_ok);
    EXPECT_EQ(allocations, 0u) << threads << " thread(s)";
    EXPECT_EQ(policy->tick(), 101);
  }
}

TEST_P(PolicyFixtures, OutputsAreBitwiseIdenticalForAnyThreadCount) {
  std::vector<std::vector<PolicyOutput>> runs;
  for (int threads : {1, 2, 3}) {
    PolicyOptions options;
    options.threads = threads;
    auto policy = Load(GetParam(), options);
    auto ref = Inputs(GetParam(), *policy);
    Observation obs;
    runs.emplace_back();
    for (int t = 0; t < ref->ticks(); ++t) {
      ref->Fill(t, &obs);
      PolicyOutput out;
      ASSERT_TRUE(policy->Step(obs, &out).ok());
      runs.back().push_back(out);
    }
  }
  for (size_t r = 1; r < runs.size(); ++r) {
    for (size_t t = 0; t < runs[0].size(); ++t) {
      EXPECT_EQ(runs[r][t].action, runs[0][t].action) << "tick " << t;
      EXPECT_EQ(runs[r][t].mode_logits, runs[0][t].mode_logits) << "tick " << t;
      EXPECT_EQ(runs[r][t].waypoint_position, runs[0][t].waypoint_position) << "tick " << t;
      EXPECT_EQ(runs[r][t].waypoint_quat_xyzw, runs[0][t].waypoint_quat_xyzw) << "tick " << t;
    }
  }
}

// fp32 blobs match PyTorch to 1e-4; f16, int8 and mixed blobs to their
// documented bounds (README; mixed: its loosest group's), bf16-conv blobs to
// 1e-2 (their largest error, the waypoint's, is 6.3e-3), with every mode
// decision equal.
double Tolerance(const std::string& fixture) {
  if (fixture.find("_int8") != std::string::npos || fixture.find("_mixed") != std::string::npos)
    return 5e-2;
  if (fixture.find("_f16") != std::string::npos) return 1e-3;
  if (fixture.find("_bf16") != std::string::npos) return 1e-2;  // measured: 6.3e-3
  return 1e-4;
}

// small_gmm_int8 picks another component than PyTorch on one tick whose two
// best reference logits are 0.0019 apart: a near tie at the int8 tolerance,
// a mismatch at a tolerance below that gap.
TEST(Parity, GmmChoiceFlipIsANearTieOnlyWithinTheTolerance) {
  auto policy = Load("small_gmm_int8", PolicyOptions{});
  auto ref = Inputs("small_gmm_int8", *policy);
  tools::ParityReport loose, tight;
  ASSERT_TRUE(tools::ReplayReference(policy.get(), *ref, 5e-2, &loose).ok());
  ASSERT_TRUE(tools::ReplayReference(policy.get(), *ref, 1e-3, &tight).ok());
  EXPECT_EQ(loose.gmm_ticks, 24);
  EXPECT_GE(loose.gmm_near_ties, 1);
  EXPECT_TRUE(loose.gmm_mismatch_ticks.empty());
  EXPECT_FALSE(tight.gmm_mismatch_ticks.empty());
  EXPECT_FALSE(tight.passed());
}

TEST_P(PolicyFixtures, MatchesPyTorchReferenceWithBothKernelSets) {
  for (bool reference_kernels : {false, true}) {
    PolicyOptions o;
    o.reference_kernels = reference_kernels;
    auto policy = Load(GetParam(), o);
    auto ref = Inputs(GetParam(), *policy);
    tools::ParityReport report;
    ASSERT_TRUE(tools::ReplayReference(policy.get(), *ref, Tolerance(GetParam()), &report).ok());
    EXPECT_TRUE(report.passed()) << tools::FormatParityTable(report);
  }
}

TEST_P(PolicyFixtures, CallerArenaGivesIdenticalOutputs) {
  size_t need = 0;
  PolicyOptions o;
  o.threads = 2;  // per-worker scratch: the size depends on the threads
  ASSERT_TRUE(
      Policy::RequiredArenaBytes(Fixture(std::string(GetParam()) + ".hblob"), o, &need).ok());
  ASSERT_GT(need, 0u);
  std::vector<uint64_t> buffer(need / 8 + 16);
  void* aligned =
      reinterpret_cast<void*>((reinterpret_cast<uintptr_t>(buffer.data()) + 63) & ~uintptr_t{63});
  o.arena = aligned;
  o.arena_bytes = need;
  auto mine = Load(GetParam(), o);
  auto owned = Load(GetParam());
  ASSERT_EQ(mine->arena_bytes(), need);
  auto ref = Inputs(GetParam(), *mine);
  Observation obs;
  PolicyOutput a, b;
  for (int t = 0; t < ref->ticks(); ++t) {
    ref->Fill(t, &obs);
    ASSERT_TRUE(mine->Step(obs, &a).ok());
    ASSERT_TRUE(owned->Step(obs, &b).ok());
    EXPECT_EQ(a.action, b.action);
    EXPECT_EQ(a.mode_logits, b.mode_logits);
    EXPECT_EQ(a.waypoint_position, b.waypoint_position);
  }
  o.arena_bytes = need - 64;
  std::unique_ptr<Policy> p;
  const Status s = Policy::Load(Fixture(std::string(GetParam()) + ".hblob"), o, &p);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("this policy needs"), std::string::npos) << s.message();
}

TEST(PolicyOptions, LockedAndPinnedPolicyGivesIdenticalOutputs) {
  PolicyOptions o;
  o.threads = 2;
  o.lock_memory = true;
  o.pin_first_cpu = 0;
  std::unique_ptr<Policy> locked;
  const Status s = Policy::Load(Fixture("low_dim.hblob"), o, &locked);
  if (!s.ok() && s.message().find("RLIMIT_MEMLOCK") != std::string::npos)
    GTEST_SKIP() << s.message();  // the locked-memory limit is the host's
  ASSERT_TRUE(s.ok()) << s.message();
  auto plain = Load("low_dim");
  auto ref = Inputs("low_dim", *plain);
  Observation obs;
  PolicyOutput a, b;
  for (int t = 0; t < ref->ticks(); ++t) {
    ref->Fill(t, &obs);
    ASSERT_TRUE(locked->Step(obs, &a).ok());
    ASSERT_TRUE(plain->Step(obs, &b).ok());
    EXPECT_EQ(a.action, b.action);
    EXPECT_EQ(a.mode_logits, b.mode_logits);
  }
}

TEST(PolicyOptions, PinningToAMissingCpuIsRejectedByName) {
  PolicyOptions o;
  o.pin_first_cpu = 4096;
  std::unique_ptr<Policy> p;
  const Status s = Policy::Load(Fixture("low_dim.hblob"), o, &p);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("pin_first_cpu 4096"), std::string::npos) << s.message();
}

INSTANTIATE_TEST_SUITE_P(Fixtures, PolicyFixtures,
                         ::testing::Values("small_two_camera", "small_gmm", "low_dim",
                                           "low_dim_normalized", "small_two_camera_f16",
                                           "small_gmm_f16", "small_two_camera_int8",
                                           "small_gmm_int8", "small_two_camera_bf16",
                                           "small_gmm_bf16", "small_two_camera_int16",
                                           "small_gmm_int16", "small_two_camera_mixed",
                                           "small_gmm_mixed"));

TEST(PolicyInput, WrongImageSizeIsRejectedByName) {
  auto policy = Load("small_two_camera");
  auto ref = Inputs("small_two_camera", *policy);
  Observation obs;
  PolicyOutput out;
  ref->Fill(0, &obs);
  obs.images[1].width = 65;
  const Status s = policy->Step(obs, &out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "camera 'ego_image': frame is 48x65x3, the policy expects 48x64x3");
  EXPECT_EQ(policy->tick(), 0);
}

TEST(PolicyInput, NaNLowDimIsRejectedAndStateIsKept) {
  auto policy = Load("low_dim");
  auto ref = Inputs("low_dim", *policy);
  Observation obs;
  PolicyOutput out, again;
  ref->Fill(0, &obs);
  ASSERT_TRUE(policy->Step(obs, &out).ok());
  ref->Fill(1, &obs);
  std::vector<float> bad(obs.low_dim[1], obs.low_dim[1] + 4);
  bad[2] = NAN;
  const float* good = obs.low_dim[1];
  obs.low_dim[1] = bad.data();
  const Status s = policy->Step(obs, &out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "low-dim input 'ee_orientation'[2] is NaN");
  EXPECT_EQ(policy->tick(), 1);
  // The rejected tick left the LSTM state alone: tick 1 matches the recording.
  obs.low_dim[1] = good;
  ASSERT_TRUE(policy->Step(obs, &again).ok());
  const float* want = ref->Output("action")->f32() + 7;
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(again.action[i], want[i], 1e-4);
}

TEST(PolicyInput, MissingLowDimIsRejected) {
  auto policy = Load("low_dim");
  Observation obs;
  PolicyOutput out;
  const Status s = policy->Step(obs, &out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "low-dim input 'ee_position': got no values, the policy expects 3");
}

TEST(PolicyInput, ResetRestartsTheEpisode) {
  auto policy = Load("low_dim");
  auto ref = Inputs("low_dim", *policy);
  Observation obs;
  PolicyOutput first, later;
  ref->Fill(0, &obs);
  ASSERT_TRUE(policy->Step(obs, &first).ok());
  for (int t = 1; t < 5; ++t) {
    ref->Fill(t, &obs);
    ASSERT_TRUE(policy->Step(obs, &later).ok());
  }
  policy->Reset();
  EXPECT_EQ(policy->tick(), 0);
  ref->Fill(0, &obs);
  ASSERT_TRUE(policy->Step(obs, &later).ok());
  EXPECT_EQ(first.action, later.action);
}

// The named-input path gives the same outputs as the indexed one, and a
// reused map steps without allocating.
TEST(PolicyInput, NamedInputsMatchIndexedInputs) {
  auto policy = Load("small_two_camera");
  auto twin = Load("small_two_camera");
  auto ref = Inputs("small_two_camera", *policy);
  const std::vector<InputSpec>& specs = policy->inputs();
  const ModelConfig& c = policy->config();
  ASSERT_EQ(specs.size(), c.cameras.size() + c.low_dim.size());
  EXPECT_EQ(specs[0].kind, InputSpec::Kind::kImage);
  EXPECT_EQ(specs[0].name, c.cameras[0].name);
  EXPECT_EQ(specs[0].shape, (std::vector<int>{c.cameras[0].height, c.cameras[0].width, 3}));
  EXPECT_EQ(specs.back().kind, InputSpec::Kind::kLowDim);
  EXPECT_EQ(specs.back().shape, std::vector<int>{c.low_dim.back().dim});
  InputMap named;
  Observation obs;
  PolicyOutput by_index, by_name;
  for (int t = 0; t < 3; ++t) {
    ref->Fill(t, &obs);
    // Given in reverse order: the map, not the caller, orders them.
    for (int i = static_cast<int>(c.low_dim.size()) - 1; i >= 0; --i)
      named.SetLowDim(c.low_dim[i].name, obs.low_dim[i], obs.low_dim_size[i]);
    for (int i = static_cast<int>(c.cameras.size()) - 1; i >= 0; --i)
      named.SetImage(c.cameras[i].name, obs.images[i]);
    if (t == 2) hydra::testing::StartCountingAllocations();
    const Status s = policy->Step(named, &by_name);
    const size_t allocations = t == 2 ? hydra::testing::StopCountingAllocations() : 0;
    EXPECT_EQ(allocations, 0u);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_TRUE(twin->Step(obs, &by_index).ok());
    EXPECT_EQ(by_name.action, by_index.action);
    EXPECT_EQ(by_name.mode_logits, by_index.mode_logits);
  }
  EXPECT_EQ(named.images().size(), c.cameras.size());
}

TEST(PolicyInput, NamedInputErrorsNameTheInput) {
  auto policy = Load("low_dim");
  auto ref = Inputs("low_dim", *policy);
  Observation obs;
  ref->Fill(0, &obs);
  PolicyOutput out;
  InputMap named;
  named.SetLowDim("ee_position", obs.low_dim[0], 3);
  Status s = policy->Step(named, &out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "input 'ee_orientation' (low-dim) is missing");
  named.SetLowDim("ee_orientation", obs.low_dim[1], 4);
  for (size_t i = 2; i < policy->config().low_dim.size(); ++i)
    named.SetLowDim(policy->config().low_dim[i].name, obs.low_dim[i], obs.low_dim_size[i]);
  named.SetLowDim("gripper_typo", obs.low_dim[0], 3);
  s = policy->Step(named, &out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  std::string names;
  for (const InputSpec& input : policy->inputs()) names += (names.empty() ? "" : ", ") + input.name;
  EXPECT_EQ(s.message(), "no low-dim input 'gripper_typo'; the policy reads: " + names);
  EXPECT_EQ(policy->tick(), 0);
}

TEST(PolicyInput, FindInputByNameAndKind) {
  auto policy = Load("small_two_camera");
  const InputSpec* spec = nullptr;
  const std::string camera = policy->config().cameras[0].name;
  ASSERT_TRUE(policy->FindInput(camera, &spec).ok());
  EXPECT_EQ(spec, &policy->inputs()[0]);
  ASSERT_TRUE(policy->FindInput(camera, &spec, InputSpec::Kind::kImage).ok());
  const Status s = policy->FindInput(camera, &spec, InputSpec::Kind::kLowDim);
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_EQ(s.message().rfind("no low-dim input '" + camera + "'; the policy reads: " + camera, 0),
            0u)
      << s.message();
  EXPECT_EQ(policy->FindInput("nope", &spec).message().rfind("no input 'nope'", 0), 0u);
}

TEST(PolicyLoad, FromMemoryMatchesFromFile) {
  const std::string path = Fixture("low_dim.hblob");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  std::vector<char> bytes;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;)
    bytes.insert(bytes.end(), buf, buf + n);
  std::fclose(f);
  std::unique_ptr<Policy> from_memory;
  // One byte off the start: the copy realigns it.
  std::vector<char> shifted(bytes.size() + 1);
  std::copy(bytes.begin(), bytes.end(), shifted.begin() + 1);
  Status s = Policy::LoadFromMemory(shifted.data() + 1, bytes.size(), {}, &from_memory);
  ASSERT_TRUE(s.ok()) << s.message();
  auto from_file = Load("low_dim");
  auto ref = Inputs("low_dim", *from_file);
  Observation obs;
  PolicyOutput a, b;
  ref->Fill(0, &obs);
  ASSERT_TRUE(from_file->Step(obs, &a).ok());
  ASSERT_TRUE(from_memory->Step(obs, &b).ok());
  EXPECT_EQ(a.action, b.action);
  std::unique_ptr<Policy> truncated;
  s = Policy::LoadFromMemory(bytes.data(), bytes.size() / 2, {}, &truncated);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("blob in memory: ", 0), 0u) << s.message();
  EXPECT_EQ(truncated, nullptr);
  s = Policy::LoadFromMemory(nullptr, bytes.size(), {}, &truncated);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "blob in memory: null data");
}

}  // namespace
}  // namespace hydra
