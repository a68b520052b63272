// Camera frame -> network input, with OpenCV, into caller (arena) memory:
// channel reorder to the model's order (alpha dropped), optional resize (in
// float), center crop, uint8 -> float times image_scale; HWC, like every
// feature map of the runtime.
// Equal to models/policy.py preprocess_frames at eval.
#pragma once

#include <cstddef>

#include "hydra/model_config.h"
#include "hydra/observation.h"
#include "hydra/status.h"

namespace hydra {

// Checks a frame against the camera's config; the message names the camera.
Status CheckFrame(const CameraConfig& cam, const ImageView& frame);

// Floats of scratch PreprocessFrame needs: the reordered uint8 crop, or with
// a resize the reordered frame, the frame as float and the resized frame.
size_t PreprocessScratchFloats(const CameraConfig& cam);

// `hwc_out` holds 3 * crop_height * crop_width floats, `scratch`
// PreprocessScratchFloats(cam). The frame must have passed
// CheckFrame. Allocates nothing.
void PreprocessFrame(const CameraConfig& cam, float image_scale, const ImageView& frame,
                     float* scratch, float* hwc_out);

}  // namespace hydra
