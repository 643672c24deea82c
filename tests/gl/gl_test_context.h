#pragma once
// Fixture for GL tests: one headless EGL context per suite (creating contexts is slow on llvmpipe), and a check
// that every case leaves no GL error behind.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "geom/error.h"
#include "gl/context.h"
#include "gl/gl.h"
#include "gl/objects.h"

namespace fish::gl::test {

class GlTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      s_context = createHeadlessContext();
    } catch (const fish::Error& e) {
      s_contextError = e.what();
    }
  }
  static void TearDownTestSuite() { s_context.reset(); }

  void SetUp() override {
    ASSERT_TRUE(s_context) << "no headless GL context: " << s_contextError;
    s_context->makeCurrent();
    ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR)) << "a GL error was pending before the case";
  }
  void TearDown() override {
    if (!s_context) return;
    const GLenum e = glGetError();
    EXPECT_EQ(e, static_cast<GLenum>(GL_NO_ERROR)) << "the case left " << glEnumName(e);
  }

  static Context& context() { return *s_context; }

 private:
  static inline std::unique_ptr<Context> s_context;
  static inline std::string s_contextError;
};

}  // namespace fish::gl::test
