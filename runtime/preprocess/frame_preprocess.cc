#include "preprocess/frame_preprocess.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace hydra {
namespace {

constexpr PixelEncoding kEncodings[] = {PixelEncoding::kConfigured, PixelEncoding::kRgb8,
                                        PixelEncoding::kBgr8,       PixelEncoding::kRgba8,
                                        PixelEncoding::kBgra8,      PixelEncoding::kMono8};

// Whether the frame's colour order is b, g, r.
bool FrameIsBgr(const CameraConfig& cam, PixelEncoding e) {
  if (e == PixelEncoding::kConfigured) return cam.frame_bgr;
  return e == PixelEncoding::kBgr8 || e == PixelEncoding::kBgra8;
}

}  // namespace

const char* PixelEncodingName(PixelEncoding encoding) {
  switch (encoding) {
    case PixelEncoding::kConfigured:
      return "configured";
    case PixelEncoding::kRgb8:
      return "rgb8";
    case PixelEncoding::kBgr8:
      return "bgr8";
    case PixelEncoding::kRgba8:
      return "rgba8";
    case PixelEncoding::kBgra8:
      return "bgra8";
    case PixelEncoding::kMono8:
      return "mono8";
  }
  return "unknown";
}

Status ParsePixelEncoding(std::string_view name, PixelEncoding* out) {
  std::string names;
  for (PixelEncoding e : kEncodings) {
    if (name == PixelEncodingName(e)) {
      *out = e;
      return Status::Ok();
    }
    names += std::string(names.empty() ? "" : ", ") + PixelEncodingName(e);
  }
  return Status(StatusCode::kInvalidArgument,
                "unknown pixel encoding '" + std::string(name) + "' (known: " + names + ")");
}

int PixelEncodingChannels(PixelEncoding encoding) {
  switch (encoding) {
    case PixelEncoding::kRgba8:
    case PixelEncoding::kBgra8:
      return 4;
    case PixelEncoding::kMono8:
      return 1;
    default:
      return 3;
  }
}

Status CheckFrame(const CameraConfig& cam, const ImageView& f) {
  // Messages are built only on failure: the success path allocates nothing.
  auto who = [&cam] { return "camera '" + cam.name + "': "; };
  if (f.data == nullptr) return Status(StatusCode::kInvalidArgument, who() + "no frame given");
  if (f.encoding == PixelEncoding::kMono8)
    return Status(StatusCode::kInvalidArgument,
                  who() + "mono8 frames cannot feed this model, which reads " +
                      (cam.model_bgr ? "BGR" : "RGB") + " (send rgb8, bgr8, rgba8 or bgra8)");
  const int channels = PixelEncodingChannels(f.encoding);
  if (f.height != cam.height || f.width != cam.width || f.channels != channels)
    return Status(StatusCode::kInvalidArgument,
                  who() + "frame is " + std::to_string(f.height) + "x" + std::to_string(f.width) +
                      "x" + std::to_string(f.channels) + ", the policy expects " +
                      std::to_string(cam.height) + "x" + std::to_string(cam.width) + "x" +
                      std::to_string(channels) +
                      (f.encoding == PixelEncoding::kConfigured
                           ? std::string()
                           : std::string(" for ") + PixelEncodingName(f.encoding)));
  if (f.row_stride != 0 && f.row_stride < static_cast<size_t>(f.width) * channels)
    return Status(StatusCode::kInvalidArgument,
                  who() + "row_stride " + std::to_string(f.row_stride) + " is shorter than a row");
  return Status::Ok();
}

size_t PreprocessScratchFloats(const CameraConfig& cam) {
  const size_t crop = size_t{3} * cam.crop_height * cam.crop_width;
  if (cam.resize_height == 0) return crop;
  const size_t frame = size_t{3} * cam.height * cam.width;
  const size_t resized = size_t{3} * cam.resize_height * cam.resize_width;
  return (frame + 3) / 4 + frame + resized;  // uint8 frame in model order, as float, resized
}

void PreprocessFrame(const CameraConfig& cam, float image_scale, const ImageView& f, float* scratch,
                     float* hwc_out) {
  const int channels = PixelEncodingChannels(f.encoding);
  const size_t stride = f.row_stride ? f.row_stride : static_cast<size_t>(f.width) * channels;
  cv::Mat frame(f.height, f.width, CV_8UC(channels), const_cast<uint8_t*>(f.data), stride);
  cv::Mat out(cam.crop_height, cam.crop_width, CV_32FC3, hwc_out);
  const cv::Rect crop(cam.crop_left(), cam.crop_top(), cam.crop_width, cam.crop_height);
  const bool swap = FrameIsBgr(cam, f.encoding) != cam.model_bgr;
  const int keep[] = {0, 0, 1, 1, 2, 2};
  const int swapped[] = {2, 0, 1, 1, 0, 2};
  if (cam.resize_height == 0) {
    if (channels == 3 && !swap) {
      frame(crop).convertTo(out, CV_32F, image_scale);
      return;
    }
    // Reorder (and drop alpha) in uint8 first; the scratch holds 12 bytes per pixel.
    const cv::Mat cropped = frame(crop);
    cv::Mat ordered(cam.crop_height, cam.crop_width, CV_8UC3, scratch);
    cv::mixChannels(&cropped, 1, &ordered, 1, swap ? swapped : keep, 3);
    ordered.convertTo(out, CV_32F, image_scale);
    return;
  }
  // Resize: the whole frame in model order, as float, resized, then cropped
  // and scaled (models/policy.py preprocess_frames does the same in torch).
  const size_t pixels = size_t{1} * f.height * f.width;
  if (channels != 3 || swap) {
    cv::Mat ordered(f.height, f.width, CV_8UC3, scratch);
    cv::mixChannels(&frame, 1, &ordered, 1, swap ? swapped : keep, 3);
    frame = ordered;
  }
  float* as_float = scratch + (3 * pixels + 3) / 4;
  cv::Mat full(f.height, f.width, CV_32FC3, as_float);
  frame.convertTo(full, CV_32F);
  cv::Mat resized(cam.resize_height, cam.resize_width, CV_32FC3, as_float + 3 * pixels);
  cv::resize(full, resized, resized.size(), 0, 0,
             cam.resize_area ? cv::INTER_AREA : cv::INTER_LINEAR);
  resized(crop).convertTo(out, CV_32F, image_scale);
}

}  // namespace hydra
