// EpisodeRecorder: a LiveLoop's committed ticks as an episode that replays
// with `hydra-rt run MODEL --observations EPISODE.npz [--events ...]`,
// `hydra-rt plot EVENTS.jsonl` and `exporter.gate MODEL --observations
// EPISODE.npz`:
//   EPISODE.npz   obs/<input> for every policy input: uint8 [T, H, W, 3]
//                 frames in the camera's configured channel order (a frame
//                 set in another encoding is converted, alpha dropped) and
//                 float32 [T, dim] vectors; zip64. Each input's ticks go to
//                 an unlinked spill file beside the npz as they come, and
//                 Close() streams them into the archive: the episode is never
//                 held in memory.
//   EVENTS.jsonl  per committed tick, the line `hydra-rt run --events` writes
//                 for it (io/event_json.h): replaying EPISODE.npz with
//                 the loop's scene, margin, timeout and tick_seconds gives the
//                 same lines, byte for byte.
// Holds are not recorded: the policy did not step on them.
//
//   std::unique_ptr<hydra::EpisodeRecorder> rec;
//   hydra::EpisodeRecorder::Open("ep.npz", "ep.jsonl", *loop, &rec);
//   loop->Tick(&tick);
//   rec->Record(*loop, tick);   // after every tick, before the next Set*
//   rec->Close();
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "hydra/export.h"
#include "hydra/live_loop.h"
#include "hydra/status.h"

namespace hydra {

class HYDRA_API EpisodeRecorder {
 public:
  // kIoError naming the path that cannot be written.
  static Status Open(const std::string& npz_path, const std::string& events_path,
                     const LiveLoop& loop, std::unique_ptr<EpisodeRecorder>* out);
  // Without Close() the npz is left incomplete (its spill files go away).
  ~EpisodeRecorder();
  EpisodeRecorder(const EpisodeRecorder&) = delete;
  EpisodeRecorder& operator=(const EpisodeRecorder&) = delete;

  // Appends `tick` if it was committed (`loop` is the loop that ran it, its
  // slots untouched since); a hold is skipped. Writes the event line at once.
  Status Record(const LiveLoop& loop, const LiveTick& tick);
  // Writes the npz (and flushes the events); the recorder is done after it.
  Status Close();
  int64_t ticks() const;

 private:
  struct Impl;
  explicit EpisodeRecorder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hydra
