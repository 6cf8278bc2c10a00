#include "render/renderer.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "render/shapes.h"
#include "render/testing/reference_raycaster.h"

namespace host3r::render {
namespace {

TEST(EglContext, InvalidPlatformChoiceFailsWithClearError) {
  ContextOptions options;
  options.platforms = {EglPlatform::kDevice};
  options.device_index = 999;
  try {
    EglContext context(options);
    FAIL() << "expected an error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no EGL platform"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("device"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace host3r::render
