#pragma once
// Whole files read back by the tests: the one read_text of the test programs.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace test_files {

// The bytes of the file at `path`, as they are (binary); "" when it cannot be opened.
inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace test_files
