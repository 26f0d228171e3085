// Linear RGBA16F frames -> 8-bit sRGB images for PNG quick looks and contact sheets.
#pragma once

#include "common/mesh.h"
#include "offscreen_target.h"

namespace dh {

// The frame's colour is premultiplied by coverage (background 0). with_alpha: RGBA with straight alpha
// (colour divided by coverage); else RGB over `background` (linear, 0..1).
Image srgb8_image(const FrameImages& frame, bool with_alpha, float background = 0.0f);

float linear_to_srgb(float linear);  // IEC 61966-2-1, clamped to 0..1

}  // namespace dh
