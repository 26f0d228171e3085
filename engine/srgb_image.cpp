#include "srgb_image.h"

#include <algorithm>
#include <cmath>

namespace dh {

float linear_to_srgb(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

Image srgb8_image(const FrameImages& f, bool with_alpha, float background) {
  Image out;
  out.width = f.width;
  out.height = f.height;
  out.channels = with_alpha ? 4 : 3;
  const size_t n = size_t(f.width) * f.height;
  out.pixels.resize(n * out.channels);
  auto to8 = [](float v) { return static_cast<uint8_t>(std::lround(linear_to_srgb(v) * 255.0f)); };
  for (size_t i = 0; i < n; ++i) {
    const float a = std::clamp(f.rgba[4 * i + 3], 0.0f, 1.0f);
    for (int c = 0; c < 3; ++c) {
      const float v = f.rgba[4 * i + c];
      out.pixels[i * out.channels + c] = to8(with_alpha ? (a > 0 ? v / a : 0.0f) : v + (1.0f - a) * background);
    }
    if (with_alpha) out.pixels[i * 4 + 3] = static_cast<uint8_t>(std::lround(a * 255.0f));
  }
  return out;
}

}  // namespace dh
