// libFuzzer target: read_states and the run-directory loader (load_run), the readers of
// files a user hands back to clothcmp. The input is split at its first NUL byte: before it,
// summary.json; after it, states.bin. Every input is a run or one BadInput, nothing else.
// Run: build-fuzz/tests/fuzz/run_dir_fuzzer -max_total_time=60 NEW_CORPUS_DIR
// tests/fuzz/run_dir_corpus (docs/hardening.md).
#define CLOTHCMP_SCRATCH_DIR_NO_GTEST  // tests/scratch_dir.h without its fixture

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "compare/comparison/compare.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "tests/scratch_dir.h"

namespace {

// The model the corpus's runs were made with: a 3x3 cloth for 0.05 s (run_dir_corpus holds
// `clothcmp run` outputs of it: summary.json, a NUL byte, states.bin).
const clothcmp::Model& model() {
  static const clothcmp::Model built = clothcmp::build_model(clothcmp::parse_scene(
      R"({"cloth": {"width": 1, "height": 1, "num_width_points": 3, "num_height_points": 3,
          "thickness": 0.01, "orientation": 0, "density": 150, "ks": 5000},
          "simulation": {"duration": 0.05}})",
      "fuzz model"));
  return built;
}

// A scratch run directory of this process, removed when it exits.
const std::filesystem::path& run_dir() {
  static const ScratchDir dir("run_dir_fuzzer");
  return dir.path();
}

void write(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::size_t split = 0;
  while (split < size && data[split] != 0) ++split;
  const std::filesystem::path& dir = run_dir();
  write(dir / "summary.json", data, split);
  const std::size_t rest = split < size ? split + 1 : size;
  write(dir / "states.bin", data + rest, size - rest);
  try {
    clothcmp::read_states(dir / "states.bin");
  } catch (const clothcmp::BadInput&) {
  }
  try {
    clothcmp::load_run(dir, model());
  } catch (const clothcmp::BadInput&) {
  }
  return 0;
}
