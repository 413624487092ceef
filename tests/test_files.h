#pragma once
// Whole files the tests read back and write: the one read_text and write_text of the test
// programs.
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

// Writes `text` to `path` as it is (binary), replacing what was there.
inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

}  // namespace test_files
