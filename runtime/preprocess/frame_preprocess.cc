#include "preprocess/frame_preprocess.h"

#include <opencv2/core.hpp>
#include <string>

namespace hydra {

Status CheckFrame(const CameraConfig& cam, const ImageView& f) {
  // Messages are built only on failure: the success path allocates nothing.
  auto who = [&cam] { return "camera '" + cam.name + "': "; };
  if (f.data == nullptr) return Status(StatusCode::kInvalidArgument, who() + "no frame given");
  if (f.height != cam.height || f.width != cam.width || f.channels != 3)
    return Status(StatusCode::kInvalidArgument,
                  who() + "frame is " + std::to_string(f.height) + "x" + std::to_string(f.width) +
                      "x" + std::to_string(f.channels) + ", the policy expects " +
                      std::to_string(cam.height) + "x" + std::to_string(cam.width) + "x3");
  if (f.row_stride != 0 && f.row_stride < static_cast<size_t>(f.width) * 3)
    return Status(StatusCode::kInvalidArgument,
                  who() + "row_stride " + std::to_string(f.row_stride) + " is shorter than a row");
  return Status::Ok();
}

void PreprocessFrame(const CameraConfig& cam, float image_scale, const ImageView& f, float* scratch,
                     float* hwc_out) {
  const size_t stride = f.row_stride ? f.row_stride : static_cast<size_t>(f.width) * 3;
  const cv::Mat frame(f.height, f.width, CV_8UC3, const_cast<uint8_t*>(f.data), stride);
  const cv::Mat crop =
      frame(cv::Rect(cam.crop_left(), cam.crop_top(), cam.crop_width, cam.crop_height));
  cv::Mat out(cam.crop_height, cam.crop_width, CV_32FC3, hwc_out);
  if (!cam.swap_channels) {
    crop.convertTo(out, CV_32F, image_scale);
    return;
  }
  cv::Mat scaled(cam.crop_height, cam.crop_width, CV_32FC3, scratch);
  crop.convertTo(scaled, CV_32F, image_scale);
  const int swap[] = {0, 2, 1, 1, 2, 0};
  cv::mixChannels(&scaled, 1, &out, 1, swap, 3);
}

}  // namespace hydra
