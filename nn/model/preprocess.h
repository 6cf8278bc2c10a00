#pragma once
// Input pipeline of the pointmap network (spec "Pre-processing", as DUSt3R's load_images):
//  - long_side (512 models): resize so the long side is image_size (round(x * size / S)),
//    then centre-crop each side down to a multiple of the patch size (box of half extents
//    ((2*cx)//p)*p/2 around cx = W//2, cy = H//2); square inputs are cropped to 4:3.
//  - short_side (224 models): resize so the long side is round(size * max(W/H, H/W)), i.e.
//    the short side is size, then a centre square crop of half extent min(cx, cy).
// Resampling is PIL's: Lanczos-3 when shrinking, bicubic (a = -0.5) when enlarging, with the
// filter support widened by the scale factor when shrinking (antialiasing), two separable
// passes rounded to 8 bit in between.
// Normalisation: RGB x -> x / 255 * 2 - 1, CHW.
#include "core/io/image.h"
#include "nn/autograd/tensor.h"
#include "nn/model/pointmap_config.h"

#include <string_view>

namespace host3r::nn {

// How a frame is cropped before the network, one spelling for the trainer (data.crop) and
// `host3r infer --crop`: kFull = the whole image (the trainer draws a random rescale and crop
// position, infer takes the centred crop of the input aspect), kHandObject = a crop about the
// principal point zoomed until the hand and object fill it.
enum class CropMode { kFull, kHandObject };
// "full" | "hand-object" (also the trainer's earlier "image" | "hand_object", so older configs
// and runs still load); throws InputError naming `what` otherwise.
CropMode parse_crop_mode(std::string_view text, std::string_view what);
const char* crop_mode_name(CropMode mode);

enum class ResampleFilter { kBicubic, kLanczos3 };

// Resize of an 8-bit image with any channel count.
core::ImageU8 resize_image(const core::ImageU8& image, int width, int height, ResampleFilter filter);
// The geometry of prepare_image for a width x height input: the size it is resized to and the
// centre crop (left, top, width, height) taken from the resized image -- the network input size.
// Throws InputError when the input is too small for one patch.
struct PrepareGeometry {
  int resized_width = 0;
  int resized_height = 0;
  int left = 0;
  int top = 0;
  int width = 0;
  int height = 0;
};
PrepareGeometry prepare_geometry(int width, int height, const PointmapNetConfig& config);
// Resize (filter chosen as above) and centre crop per config.resize / image_size / patch_size.
// Grey and RGBA inputs are converted to RGB first.
core::ImageU8 prepare_image(const core::ImageU8& image, const PointmapNetConfig& config);
// [1, 3, H, W] in [-1, 1] from an RGB image.
Tensor image_to_tensor(const core::ImageU8& rgb);

}  // namespace host3r::nn
