#include "datagen/grasp_preview.h"

#include <gtest/gtest.h>

#include "datagen/objects.h"
#include "datagen/open_hand.h"

namespace host3r::datagen {
namespace {

TEST(GraspPreview, SheetShowsHandAndObject) {
  const HandModel hand = load_open_hand(default_open_hand_path());
  core::Rng rng(4, 1);
  const core::TriangleMesh mug = make_object(ObjectCategory::kMug, rng);
  const MeshSdf sdf(mug);
  PreviewItem item{&mug, synthesize_grasp(hand, sdf, 2, 0)};
  ASSERT_TRUE(item.grasp.valid);
  render::Renderer renderer;
  PreviewOptions options;
  options.tile = 96;
  const core::ImageU8 sheet = grasp_contact_sheet(renderer, hand, {item, item}, options);
  EXPECT_EQ(sheet.width, 3 * 96 + 4 * options.border);
  EXPECT_EQ(sheet.height, 2 * 96 + 3 * options.border);
  // Inside each tile, a good share of pixels differs from the background colour.
  const int x0 = options.border, y0 = options.border;
  int foreground = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const int r = sheet.at(x0 + x, y0 + y, 0), g = sheet.at(x0 + x, y0 + y, 1), b = sheet.at(x0 + x, y0 + y, 2);
      if (std::abs(r - 235) + std::abs(g - 235) + std::abs(b - 242) > 30) ++foreground;
    }
  EXPECT_GT(foreground, 96 * 96 / 10);
  // Both rows show the same grasp: identical pixels.
  for (int x = 0; x < sheet.width; ++x)
    EXPECT_EQ(sheet.at(x, y0 + 40, 0), sheet.at(x, y0 + 96 + options.border + 40, 0));
}

}  // namespace
}  // namespace host3r::datagen
