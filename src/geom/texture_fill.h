#pragma once
// Colours under the transparent texels of a cut-out texture, so that nothing that samples it (bilinear filtering,
// mipmaps, an OPAQUE glTF material that ignores alpha, a UV that lands a texel outside the mask) sees the black that
// seg::cutoutTexture leaves outside the mask. Plain image math (geom has no OpenCV).
#include "image.h"

namespace fish {

struct TextureFillOptions {
  // Texels with alpha >= this are sources (opaque); every other texel gets a filled colour.
  int opaqueAlpha = 128;
  // Source texels within this many texels (4-neighbour steps) of a non-source texel are refilled too: the outermost
  // ring of a segmentation mask mixes the fish with the background (the "background colour on the ridge"), so its
  // colours are replaced by the ones just inside. Their alpha stays.
  int erodeTexels = 1;
  // Only texels within this many texels (Chebyshev) of a source's bounding box are written; beyond it the texture
  // stays as it was (zeros, which keeps the crop a model file stores small).
  int margin = 4;
};

// Push-pull fill (a mip pyramid of the source colours weighted by coverage, pulled back down): each non-source texel
// gets a smooth blend of the nearest source colours; source texels keep their colours; alpha is never changed.
// Idempotent: the result depends only on the source texels, which it does not change. RGBA (4 channels) only;
// anything else, or an image without sources, is left as it is.
void fillTransparentColors(Image& rgba, const TextureFillOptions& options = {});

}  // namespace fish
