// Streams NumPy .npz files (as np.savez writes them: a zip of uncompressed
// .npy entries) to disk one entry at a time; nothing is held in memory but
// the current entry's header. Entries are f32 or u8 arrays in C order whose
// shape is known when they begin; their bytes follow in any number of
// Append calls. With zip64 every entry and the end records are written in
// zip64 form (no 4 GiB limit; numpy and hydra-rt read both); without it an
// entry or archive past 4 GiB is an error.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "hydra/status.h"

namespace hydra {

enum class NpyDtype { kF32, kU8 };

class NpzWriter {
 public:
  static Status Create(const std::string& path, bool zip64, std::unique_ptr<NpzWriter>* out);
  ~NpzWriter();

  // Starts entry `key`.npy; the previous one must have ended.
  Status Begin(const std::string& key, NpyDtype dtype, const std::vector<int64_t>& shape);
  Status Append(const void* data, size_t bytes);
  // Ends the entry: exactly its shape's bytes must have been appended.
  Status End();
  // Writes the central directory; the file is complete after this.
  Status Close();

 private:
  struct Entry {
    std::string name;
    uint64_t offset = 0, size = 0;
    uint32_t crc = 0;
  };
  NpzWriter() = default;
  Status Write(const void* data, size_t bytes);
  Status Fail(const std::string& what);

  std::string path_;
  bool zip64_ = false;
  FILE* file_ = nullptr;
  uint64_t written_ = 0;
  std::vector<Entry> entries_;
  bool open_entry_ = false;
  uint64_t remaining_ = 0;  // data bytes the open entry still needs
};

}  // namespace hydra
