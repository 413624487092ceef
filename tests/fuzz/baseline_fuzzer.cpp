// libFuzzer target: read_baseline, the reader of a stored regression baseline, which a
// repository someone else writes hands to clothcmp. The input is baseline.json; beside it
// are the states and the pictures of tests/baselines/drape_sphere_small, so that an input
// that parses goes on to the states and picture checks. Every input is a baseline or one
// BadInput, nothing else.
// Run: build-fuzz/tests/fuzz/baseline_fuzzer -max_total_time=60 NEW_CORPUS_DIR
// tests/baselines (docs/hardening.md).
#define CLOTHCMP_SCRATCH_DIR_NO_GTEST  // tests/scratch_dir.h without its fixture

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "compare/regress/baseline.h"
#include "core/text.h"
#include "tests/scratch_dir.h"

namespace {

namespace fs = std::filesystem;

// A scratch baseline directory of this process, with the real states and pictures.
const fs::path& baseline_dir() {
  static const ScratchDir scratch("baseline_fuzzer");
  static const fs::path dir = [] {
    const fs::path real = fs::path(CLOTHCMP_SOURCE_DIR) / "tests/baselines/drape_sphere_small";
    const fs::path copy = scratch.path() / "drape_sphere_small";
    fs::create_directories(copy);
    fs::copy(real / "states", copy / "states", fs::copy_options::recursive);
    for (const auto& entry : fs::directory_iterator(real)) {  // the pictures
      if (entry.path().extension() == ".png")
        fs::copy_file(entry.path(), copy / entry.path().filename());
    }
    return copy;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path& dir = baseline_dir();
  {
    std::ofstream out(dir / "baseline.json", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    clothcmp::read_baseline(dir);
  } catch (const clothcmp::BadInput&) {
  }
  return 0;
}
