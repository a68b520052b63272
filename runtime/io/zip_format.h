// The zip records of an .npz (PKWARE APPNOTE: local and central headers, the
// end records, zip64's) and the npy magic, for the reader (io/npz.cc) and
// the writer (io/npz_writer.cc).
#pragma once

#include <cstdint>

namespace hydra::zip {

constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50, kZip64LocatorSig = 0x07064b50;
// A 32-bit size or offset field holding this has its value in the zip64 extra field.
constexpr uint32_t k32 = 0xFFFFFFFFu;
constexpr char kNpyMagic[] = "\x93NUMPY";

}  // namespace hydra::zip
