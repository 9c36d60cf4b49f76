#pragma once
// Scratch directories and file reading for the tests.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace markerservo::test {

/// A directory for this test program's files, `markerservo_<tag>_<pid>` under the system's
/// temporary directory, created when missing. The process id keeps parallel runs of the
/// same program apart; the same call in one process returns the same directory.
inline std::filesystem::path temp_dir(const std::string& tag) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                  ("markerservo_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(p);
  return p;
}

/// A fresh, empty directory for the running test alone: `temp_dir(tag)` / suite_name, its
/// '/' of parameterised names replaced by '_'. Emptied on every call, so that a file left by
/// an earlier run never makes a test pass.
inline std::filesystem::path test_dir(const std::string& tag) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info == nullptr ? std::string("outside_a_test")
                                     : std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path dir = temp_dir(tag) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// The whole content of a file, bytes as they are; empty when it cannot be read.
inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace markerservo::test
