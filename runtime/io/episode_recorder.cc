#include "hydra/episode_recorder.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "io/event_json.h"
#include "io/npz_writer.h"

namespace hydra {
namespace {

struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

Status CannotWrite(const std::string& path) {
  return Status(StatusCode::kIoError, "cannot write " + path + ": " + std::strerror(errno));
}

// Whether a frame's colour order is b, g, r (PixelEncoding's contract).
bool FrameIsBgr(const CameraConfig& cam, PixelEncoding e) {
  if (e == PixelEncoding::kConfigured) return cam.frame_bgr;
  return e == PixelEncoding::kBgr8 || e == PixelEncoding::kBgra8;
}

}  // namespace

struct EpisodeRecorder::Impl {
  std::string npz_path, events_path;
  ModelConfig config;
  int position = -1, orientation = -1;
  std::vector<File> spill;  // per input, cameras first (config order)
  File events;
  std::vector<uint8_t> row;  // one frame row in the configured order
  int64_t ticks = 0;
  bool closed = false;

  Status WriteFrame(size_t i, const ImageView& f);
};

Status EpisodeRecorder::Impl::WriteFrame(size_t i, const ImageView& f) {
  const CameraConfig& cam = config.cameras[i];
  const int channels = PixelEncodingChannels(f.encoding);
  const bool swap = FrameIsBgr(cam, f.encoding) != cam.frame_bgr;
  const size_t stride = f.row_stride ? f.row_stride : static_cast<size_t>(f.width) * channels;
  for (int y = 0; y < f.height; ++y) {
    const uint8_t* src = f.data + stride * y;
    for (int x = 0; x < f.width; ++x)
      for (int k = 0; k < 3; ++k) row[3 * x + k] = src[channels * x + (swap ? 2 - k : k)];
    if (std::fwrite(row.data(), 1, row.size(), spill[i].get()) != row.size())
      return CannotWrite(npz_path + " (spill)");
  }
  return Status::Ok();
}

EpisodeRecorder::EpisodeRecorder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EpisodeRecorder::~EpisodeRecorder() = default;

Status EpisodeRecorder::Open(const std::string& npz_path, const std::string& events_path,
                             const LiveLoop& loop, std::unique_ptr<EpisodeRecorder>* out) {
  auto impl = std::make_unique<Impl>();
  impl->npz_path = npz_path;
  impl->events_path = events_path;
  impl->config = loop.policy().config();
  const ModelConfig& c = impl->config;
  Status s = FindPoseInputs(c, &impl->position, &impl->orientation);
  if (!s.ok()) return s;
  impl->events.reset(std::fopen(events_path.c_str(), "w"));
  if (!impl->events) return CannotWrite(events_path);
  const size_t inputs = c.cameras.size() + c.low_dim.size();
  for (size_t i = 0; i < inputs; ++i) {
    const std::string path = npz_path + ".spill" + std::to_string(i);
    File f(std::fopen(path.c_str(), "w+b"));
    if (!f || unlink(path.c_str()) != 0) return CannotWrite(path);
    impl->spill.push_back(std::move(f));
  }
  int widest = 0;
  for (const CameraConfig& cam : c.cameras) widest = std::max(widest, cam.width);
  impl->row.resize(static_cast<size_t>(widest) * 3);
  out->reset(new EpisodeRecorder(std::move(impl)));
  return Status::Ok();
}

Status EpisodeRecorder::Record(const LiveLoop& loop, const LiveTick& tick) {
  Impl& m = *impl_;
  if (m.closed) return Status(StatusCode::kFailedPrecondition, m.npz_path + ": recorder closed");
  if (tick.hold != HoldReason::kNone) return Status::Ok();
  const Observation& obs = loop.observation();
  const ModelConfig& c = m.config;
  for (size_t i = 0; i < c.cameras.size(); ++i) {
    m.row.resize(static_cast<size_t>(c.cameras[i].width) * 3);
    const Status s = m.WriteFrame(i, obs.images[i]);
    if (!s.ok()) return s;
  }
  for (size_t i = 0; i < c.low_dim.size(); ++i) {
    const size_t n = static_cast<size_t>(c.low_dim[i].dim);
    if (std::fwrite(obs.low_dim[i], sizeof(float), n, m.spill[c.cameras.size() + i].get()) != n)
      return CannotWrite(m.npz_path + " (spill)");
  }
  Pose eef;
  for (int i = 0; i < 3; ++i) eef.position[i] = obs.low_dim[m.position][i];
  for (int i = 0; i < 4; ++i) eef.quat_xyzw[i] = obs.low_dim[m.orientation][i];
  const std::string line = TickEventJson(static_cast<int>(tick.tick), eef, tick.result);
  if (std::fprintf(m.events.get(), "%s\n", line.c_str()) < 0) return CannotWrite(m.events_path);
  ++m.ticks;
  return Status::Ok();
}

Status EpisodeRecorder::Close() {
  Impl& m = *impl_;
  if (m.closed) return Status(StatusCode::kFailedPrecondition, m.npz_path + ": recorder closed");
  m.closed = true;
  if (std::fclose(m.events.release()) != 0) return CannotWrite(m.events_path);
  std::unique_ptr<NpzWriter> w;
  Status s = NpzWriter::Create(m.npz_path, /*zip64=*/true, &w);
  if (!s.ok()) return s;
  const ModelConfig& c = m.config;
  std::vector<uint8_t> chunk(1 << 20);
  for (size_t i = 0; s.ok() && i < m.spill.size(); ++i) {
    const bool image = i < c.cameras.size();
    const std::string key =
        "obs/" + (image ? c.cameras[i].name : c.low_dim[i - c.cameras.size()].name);
    std::vector<int64_t> shape = {m.ticks};
    if (image) {
      shape.insert(shape.end(), {c.cameras[i].height, c.cameras[i].width, 3});
    } else {
      shape.push_back(c.low_dim[i - c.cameras.size()].dim);
    }
    s = w->Begin(key, image ? NpyDtype::kU8 : NpyDtype::kF32, shape);
    FILE* f = m.spill[i].get();
    if (s.ok() && std::fseek(f, 0, SEEK_SET) != 0) s = CannotWrite(m.npz_path + " (spill)");
    for (size_t n; s.ok() && (n = std::fread(chunk.data(), 1, chunk.size(), f)) > 0;)
      s = w->Append(chunk.data(), n);
    if (s.ok()) s = w->End();
  }
  m.spill.clear();
  return s.ok() ? w->Close() : s;
}

int64_t EpisodeRecorder::ticks() const { return impl_->ticks; }

}  // namespace hydra
