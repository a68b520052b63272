// Policy::metadata(), the version and the load log line.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fixture_path.h"
#include "hydra/blob.h"
#include "hydra/log.h"
#include "hydra/policy.h"
#include "hydra/version.h"

namespace hydra {
namespace {

TEST(Version, MacrosAndLibraryAgree) {
  EXPECT_STREQ(Version(), HYDRA_VERSION_STRING);
  EXPECT_EQ(HYDRA_VERSION_NUMBER,
            HYDRA_VERSION_MAJOR * 10000 + HYDRA_VERSION_MINOR * 100 + HYDRA_VERSION_PATCH);
}

TEST(PolicyMetadata, HoldsTheBlobVersionChecksumAndConfig) {
  const std::string path = testing::Fixture("small_two_camera.hblob");
  std::unique_ptr<Policy> p;
  ASSERT_TRUE(Policy::Load(path, {}, &p).ok());
  std::unique_ptr<Blob> blob;
  ASSERT_TRUE(Blob::Open(path, &blob).ok());
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", blob->checksum());
  const std::string& m = p->metadata();
  EXPECT_EQ(m.rfind("{\"blob_version\": " + std::to_string(blob->version()) + ", \"bytes\": " +
                        std::to_string(blob->size()) + ", \"checksum\": \"crc32:" + crc +
                        "\", \"config\": " + std::string(blob->config_json()),
                    0),
            0u)
      << m.substr(0, 200);
  const std::string meta = ", \"metadata\": " + std::string(blob->metadata_json()) + "}";
  ASSERT_GT(m.size(), meta.size());
  EXPECT_EQ(m.substr(m.size() - meta.size()), meta);
  EXPECT_NE(meta.find("{\"format\": \"hydra-metadata\", \"provenance\": {"), std::string::npos)
      << meta;
}

TEST(PolicyLog, ALoadReportsArenaThreadsAndKernels) {
  std::vector<std::string> lines;
  SetLogCallback(
      [](LogLevel level, const char* message, void* user) {
        EXPECT_EQ(level, LogLevel::kInfo);
        static_cast<std::vector<std::string>*>(user)->push_back(message);
      },
      &lines);
  PolicyOptions options;
  options.threads = 2;
  std::unique_ptr<Policy> fast, p;
  const std::string path = testing::Fixture("small_two_camera.hblob");
  ASSERT_TRUE(Policy::Load(path, options, &fast).ok());
  options.reference_kernels = true;
  ASSERT_TRUE(Policy::Load(path, options, &p).ok());
  SetLogCallback(nullptr, nullptr);
  ASSERT_TRUE(Policy::Load(path, options, &p).ok());  // no callback: nothing reported
  // Each load: its line, then one per op ("  op i STAGE: KERNEL").
  const size_t ops = fast->kernels().size();
  ASSERT_EQ(lines.size(), 2 * (1 + ops));
  EXPECT_EQ(lines[0].rfind("loaded " + path + " in ", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find(" bytes, arena " + std::to_string(fast->arena_bytes())),
            std::string::npos)
      << lines[0];
  EXPECT_NE(
      lines[0].find(std::string(", 2 thread(s), fast kernels, CPU level ") + fast->cpu_level()),
      std::string::npos)
      << lines[0];
  EXPECT_EQ(lines[1], "  op 0 " + fast->kernels()[0].stage + ": " + fast->kernels()[0].kernel);
  EXPECT_NE(lines[1 + ops].find(", 1 thread(s), reference kernels"), std::string::npos)
      << lines[1 + ops];
}

}  // namespace
}  // namespace hydra
