// libFuzzer target: the scene loader and the model builder. Every input is either a scene
// or one clear BadInput; nothing else (a crash, a sanitizer report, another exception) may
// come out. Run: build-fuzz/tests/fuzz/scene_fuzzer -max_total_time=60 NEW_CORPUS_DIR
// tests/fuzz/scene_corpus scenes scenes/hard scenes/cs184 (docs/hardening.md).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/model.h"
#include "core/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const clothcmp::SceneDef scene = clothcmp::parse_scene(text, "fuzz.json");
    // A grid the loader accepts may be large; build only what one input can afford, so
    // the fuzzer spends its time on the loader's paths, not on allocating a big cloth.
    const long long points = static_cast<long long>(scene.cloth.num_width_points) *
                             static_cast<long long>(scene.cloth.num_height_points);
    if (points <= 64 * 64) {
      const clothcmp::Model model = clothcmp::build_model(scene);
      if (model.initial_positions.size() != static_cast<std::size_t>(points)) __builtin_trap();
    }
  } catch (const clothcmp::BadInput&) {
    // The one allowed failure: a clear line for the user.
  }
  return 0;
}
