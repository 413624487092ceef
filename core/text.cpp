#include "core/text.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace clothcmp {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  const auto lower = [](char c) {
    return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
  };
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t substitute = diagonal + (lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1);
      row[j] = std::min({above + 1, row[j - 1] + 1, substitute});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string closest_name(std::string_view name, std::span<const std::string_view> candidates) {
  std::string_view best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const std::string_view candidate : candidates) {
    const std::size_t distance = edit_distance(name.substr(0, 256), candidate);
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  if (!best.empty() && best_distance <= std::max<std::size_t>(2, best.size() / 3)) {
    return std::string(best);
  }
  // A prefix of a longer name ("bullet" for "bullet-classic") is a typo too.
  for (const std::string_view candidate : candidates) {
    if (name.size() >= 3 && candidate.size() > name.size() &&
        edit_distance(name, candidate.substr(0, name.size())) <= 1) {
      return std::string(candidate);
    }
  }
  return "";
}

std::string join(std::span<const std::string_view> names, std::string_view separator) {
  std::string out;
  for (const std::string_view name : names) {
    if (!out.empty()) out += separator;
    out += name;
  }
  return out;
}

std::string join(const std::vector<std::string>& names, std::string_view separator) {
  std::vector<std::string_view> views(names.begin(), names.end());
  return join(std::span<const std::string_view>(views), separator);
}

}  // namespace clothcmp
