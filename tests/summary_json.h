#pragma once
// Reading a comparison's summary.json in a test.
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace summary_json {

// The pair of summary.json's "refinement" section whose run b is labelled `b`.
inline const nlohmann::json& refined_pair(const nlohmann::json& summary, const std::string& b) {
  for (const nlohmann::json& pair : summary.at("refinement").at("pairs")) {
    if (pair.at("b") == b) return pair;
  }
  throw std::runtime_error("no refinement pair with " + b);
}

}  // namespace summary_json
