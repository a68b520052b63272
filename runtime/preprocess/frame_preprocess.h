// Camera frame -> network input, with OpenCV, into caller (arena) memory:
// center crop, channel reorder to the model's order (alpha dropped), uint8 ->
// float times image_scale; HWC, like every feature map of the runtime.
// Equal to models/policy.py preprocess_frames at eval.
#pragma once

#include "hydra/model_config.h"
#include "hydra/observation.h"
#include "hydra/status.h"

namespace hydra {

// Checks a frame against the camera's config; the message names the camera.
Status CheckFrame(const CameraConfig& cam, const ImageView& frame);

// `hwc_out` and `scratch` hold 3 * crop_height * crop_width floats each
// (scratch holds the reordered uint8 crop). The frame must have passed
// CheckFrame. Allocates nothing.
void PreprocessFrame(const CameraConfig& cam, float image_scale, const ImageView& frame,
                     float* scratch, float* hwc_out);

}  // namespace hydra
