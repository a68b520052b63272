// The blob's CRC-32 (zlib's): the check value of the standard, and chaining.
#include "util/crc32.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace hydra {
namespace {

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(Crc32(s.data(), s.size()), 0xCBF43926u);  // CRC-32/ISO-HDLC check value
  EXPECT_EQ(Crc32(s.data(), 0), 0u);
}

TEST(Crc32, UpdateChainsPieces) {
  std::vector<unsigned char> bytes(100000);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<unsigned char>(i * 131 + 7);
  const uint32_t whole = Crc32(bytes.data(), bytes.size());
  for (size_t cut : {size_t{0}, size_t{1}, size_t{4096}, bytes.size() - 1}) {
    const uint32_t head = Crc32(bytes.data(), cut);
    EXPECT_EQ(Crc32Update(head, bytes.data() + cut, bytes.size() - cut), whole) << cut;
  }
  bytes[5000] ^= 1;
  EXPECT_NE(Crc32(bytes.data(), bytes.size()), whole);
}

}  // namespace
}  // namespace hydra
