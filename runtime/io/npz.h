// NumPy .npz files as np.savez writes them: a zip of uncompressed ("stored")
// .npy entries, zip64 or not. Compressed archives (np.savez_compressed) are
// refused with a message saying so. Reads npy format 1.0-3.0, little-endian
// u1/f4/f8 in C order; writes f32 arrays.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hydra/status.h"

namespace hydra {

struct NpyArray {
  std::string dtype;  // "u1", "f4" or "f8"
  std::vector<int64_t> shape;
  std::vector<uint8_t> data;  // little-endian, C order

  int64_t numel() const;         // fits in int64_t for every array ReadNpz returns
  std::string Describe() const;  // e.g. "u1 [13, 84, 84, 3]"
};

// Every array of an .npz whose key (the entry name without ".npy") starts
// with `prefix`, by key; other entries are skipped unread.
Status ReadNpz(const std::string& path, const std::string& prefix,
               std::map<std::string, NpyArray>* out);
// The same for the bytes of an .npz; `path` only names it in errors.
Status ParseNpz(const std::string& path, const std::vector<uint8_t>& file,
                const std::string& prefix, std::map<std::string, NpyArray>* out);

struct NpzEntry {
  std::string key;
  std::vector<int64_t> shape;
  const std::vector<float>* values;  // numel(shape) floats
};

// Writes f32 arrays as an uncompressed .npz readable by np.load (io/npz_writer.h).
Status WriteNpz(const std::string& path, const std::vector<NpzEntry>& entries);

}  // namespace hydra
