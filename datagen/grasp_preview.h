#pragma once
// Contact sheets of grasps for a person to look at: one row per grasp, one column per view
// (three fixed view directions around the hand-object bounding sphere), rendered off-screen
// with render::Renderer (object textured, hand in skin vertex colours).
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "core/io/image.h"
#include "datagen/grasp.h"
#include "render/renderer.h"

namespace host3r::datagen {

struct PreviewOptions {
  int tile = 256;          // pixels per view (square)
  double fov_deg = 40.0;   // horizontal field of view
  int border = 2;          // pixels between tiles
};

struct PreviewItem {
  const core::TriangleMesh* object = nullptr;  // object frame
  Grasp grasp;
};

// Renders the sheet (RGB8). The renderer must be used from this thread only.
core::ImageU8 grasp_contact_sheet(render::Renderer& renderer, const HandModel& hand,
                                  const std::vector<PreviewItem>& items, const PreviewOptions& options = {});

}  // namespace host3r::datagen
