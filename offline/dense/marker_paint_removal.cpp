#include "dense/marker_paint_removal.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace dh {
namespace {

// The dots' texels grown by `grow` texels (a square neighbourhood), as one mask (W × H, 1 = to fill).
std::vector<std::uint8_t> grown_dot_mask(const Image& image, const std::vector<std::vector<int>>& dots, int grow) {
  const int W = image.width, H = image.height;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(W) * H, 0);
  for (const std::vector<int>& dot : dots)
    for (int i : dot) {
      const int x = i % W, y = i / W;
      for (int dy = -grow; dy <= grow; ++dy)
        for (int dx = -grow; dx <= grow; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u >= 0 && u < W && v >= 0 && v < H) mask[static_cast<std::size_t>(v) * W + u] = 1;
        }
    }
  return mask;
}

// One connected piece of the mask: Laplace's equation per colour channel with the texels around it fixed,
// started from their mean colour. Returns the sweeps taken; `change` gets the last sweep's largest change.
int fill_piece(const std::vector<int>& piece, const std::vector<std::uint8_t>& mask, Image* image,
               const PaintRemovalOptions& options, double* change) {
  const int W = image->width, H = image->height, C = image->channels;
  std::vector<std::array<double, 3>> value(piece.size());
  // Ring mean: the start.
  std::array<double, 3> ring{0, 0, 0};
  int ring_count = 0;
  const auto neighbours = [&](int i, auto&& visit) {
    const int x = i % W, y = i / W;
    if (x > 0) visit(i - 1);
    if (x + 1 < W) visit(i + 1);
    if (y > 0) visit(i - W);
    if (y + 1 < H) visit(i + W);
  };
  for (int i : piece)
    neighbours(i, [&](int n) {
      if (mask[n]) return;
      for (int c = 0; c < 3; ++c) ring[c] += image->pixels[static_cast<std::size_t>(n) * C + c];
      ++ring_count;
    });
  if (ring_count == 0) return 0;  // the whole image is paint: nothing to fill from
  for (double& r : ring) r /= ring_count;
  std::fill(value.begin(), value.end(), ring);
  // Texel index → position in `piece` for the masked neighbours (a sorted copy keeps the lookup cheap).
  std::vector<std::pair<int, int>> order(piece.size());
  for (size_t k = 0; k < piece.size(); ++k) order[k] = {piece[k], static_cast<int>(k)};
  std::sort(order.begin(), order.end());
  const auto slot = [&](int texel) {
    return std::lower_bound(order.begin(), order.end(), std::make_pair(texel, -1))->second;
  };
  constexpr double kOmega = 1.8;  // over-relaxation
  int sweep = 0;
  for (; sweep < options.max_sweeps; ++sweep) {
    double largest = 0;
    for (size_t k = 0; k < piece.size(); ++k) {
      std::array<double, 3> sum{0, 0, 0};
      int count = 0;
      neighbours(piece[k], [&](int n) {
        const bool free = mask[n];
        for (int c = 0; c < 3; ++c)
          sum[c] += free ? value[slot(n)][c] : image->pixels[static_cast<std::size_t>(n) * C + c];
        ++count;
      });
      for (int c = 0; c < 3; ++c) {
        const double next = value[k][c] + kOmega * (sum[c] / count - value[k][c]);
        largest = std::max(largest, std::abs(next - value[k][c]));
        value[k][c] = next;
      }
    }
    *change = largest;
    if (largest < options.tolerance) break;
  }
  for (size_t k = 0; k < piece.size(); ++k)
    for (int c = 0; c < 3; ++c)
      image->pixels[static_cast<std::size_t>(piece[k]) * C + c] =
          static_cast<std::uint8_t>(std::clamp(std::lround(value[k][c]), 0l, 255l));
  return sweep + 1;
}

}  // namespace

PaintRemovalResult remove_marker_paint(Image* image, const PaintRemovalOptions& options) {
  PaintRemovalResult r;
  if (image->empty() || image->channels < 3) return r;
  std::vector<std::vector<int>> dots;
  for (std::vector<int>& blob : paint_blobs(*image, options.paint)) {
    if (static_cast<int>(blob.size()) > options.max_blob_texels)
      ++r.kept_blobs;
    else
      dots.push_back(std::move(blob));
  }
  r.blobs = static_cast<int>(dots.size());
  std::vector<std::uint8_t> mask = grown_dot_mask(*image, dots, options.grow_texels);
  // The grown mask's connected pieces, each filled on its own.
  const int W = image->width, H = image->height;
  std::vector<std::uint8_t> seen(mask.size(), 0);
  for (int start = 0; start < W * H; ++start) {
    if (!mask[start] || seen[start]) continue;
    std::vector<int> piece{start};
    seen[start] = 1;
    for (size_t k = 0; k < piece.size(); ++k) {
      const int i = piece[k], x = i % W, y = i / W;
      const int next[4] = {x > 0 ? i - 1 : -1, x + 1 < W ? i + 1 : -1, y > 0 ? i - W : -1, y + 1 < H ? i + W : -1};
      for (int n : next)
        if (n >= 0 && mask[n] && !seen[n]) seen[n] = 1, piece.push_back(n);
    }
    double change = 0;
    const int sweeps = fill_piece(piece, mask, image, options, &change);
    r.texels += static_cast<int>(piece.size());
    if (sweeps > r.sweeps) r.sweeps = sweeps, r.last_change = change;
  }
  return r;
}

}  // namespace dh
