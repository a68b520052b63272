// Camera frame -> network input, with OpenCV, into caller (arena) memory:
// center crop, uint8 -> float times image_scale, channel reorder, HWC -> CHW.
// Equal to models/policy.py preprocess_frames at eval.
#pragma once

#include "hydra/model_config.h"
#include "hydra/observation.h"
#include "hydra/status.h"

namespace hydra {

// Checks a frame against the camera's config; the message names the camera.
Status CheckFrame(const CameraConfig& cam, const ImageView& frame);

// `hwc_scratch` holds 3 * crop_height * crop_width floats; channel c of the
// output is the crop_height x crop_width plane at chw_out + c * plane_stride.
// The frame must have passed CheckFrame. Allocates nothing.
void PreprocessFrame(const CameraConfig& cam, float image_scale, const ImageView& frame,
                     float* hwc_scratch, float* chw_out, size_t plane_stride);

}  // namespace hydra
