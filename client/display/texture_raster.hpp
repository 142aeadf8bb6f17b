#pragma once
// Paints triangles of a picture onto a canvas: each output pixel whose centre lies in the
// triangle takes the picture's colour at the matching point (an affine map per triangle,
// sampled bilinearly). A centre on an edge two triangles share belongs to exactly one of them
// (the top-left rule, on a grid of 1/256 pixel), so a mesh of triangles paints every pixel of
// its area once: no seams, no overlaps.
#include <array>

#include "client/display/coverage_raster.hpp"
#include "client/display/rgba_image.hpp"

namespace avspeech::display {

// `to`: the triangle on the canvas (its pixels); `from`: the same triangle on the picture (its
// pixels). Returns the pixels it may have painted (empty if none).
PixelBox paint_textured_triangle(const Canvas& canvas, const std::array<FPoint, 3>& to,
                                 const std::array<FPoint, 3>& from, const RgbaImage& picture);

}  // namespace avspeech::display
