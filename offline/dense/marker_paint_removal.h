// The painted markers taken out of a colour map: the model's texture is the reference scan's, which shows
// the capture's white dots (paper Fig. 1); a talking head for a learner should show skin. Every paint blob
// (marker_dots.h's colour test) small enough to be a dot, grown by a few texels to take its soft edge, is
// filled with the smoothest colour through the skin around it: Laplace's equation over the blob with the
// ring of texels around it fixed, solved by successive over-relaxation.
#pragma once

#include "common/mesh.h"
#include "dense/marker_dots.h"

namespace dh {

struct PaintRemovalOptions {
  MarkerDotOptions paint;       // the colour test of a paint texel
  int max_blob_texels = 4000;   // a larger white area is not a dot, and is kept
  // The dot's soft edge. Measured against the sample's skin painted without dots, the error summed over
  // every texel at grow 0 / 1 / 2 / 3: 512², 136 / 52 / 96 / 152 k (painted 686 k); 1024², — / 104 / 180 /
  // 261 k (painted 2 727 k).
  int grow_texels = 1;
  int max_sweeps = 2000;
  double tolerance = 0.05;      // stop when no texel changes by more than this (0–255 units) in a sweep
};

struct PaintRemovalResult {
  int blobs = 0;           // dots removed
  int kept_blobs = 0;      // paint blobs too large to be dots
  int texels = 0;          // texels filled
  int sweeps = 0;          // of the slowest fill
  double last_change = 0;  // its largest change in the last sweep (0–255 units)
};

// image: RGB or RGBA, 8 bits (alpha is left alone). Changes the image in place.
PaintRemovalResult remove_marker_paint(Image* image, const PaintRemovalOptions& options = {});

}  // namespace dh
