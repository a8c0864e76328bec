// For the one-pass reader tests: a bad file must fail load_mesh with exactly the message the
// format's pre-check (io/mesh_validate.h, in front of assimp) gives for it.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/file_util.h"
#include "io/mesh_io.h"
#include "io/mesh_validate.h"

namespace texture::test {

inline void expect_the_pre_checks_error(const std::filesystem::path& p, const std::string& ext) {
  std::string expected;
  try {
    prevalidate_mesh_file(p.string(), ext, read_file_bytes(p));
  } catch (const Error& e) {
    expected = e.what();
  }
  ASSERT_FALSE(expected.empty()) << "the pre-check accepts this case";
  try {
    (void)load_mesh(p.string());
    ADD_FAILURE() << "loaded a bad file";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), expected);
  }
}

}  // namespace texture::test
