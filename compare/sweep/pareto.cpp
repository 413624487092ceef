#include "compare/sweep/pareto.h"

#include <algorithm>
#include <cmath>

namespace clothcmp {

std::vector<bool> pareto_front(std::span<const double> cost, std::span<const double> error) {
  const std::size_t n = std::min(cost.size(), error.size());
  const auto usable = [&](std::size_t i) {
    return std::isfinite(cost[i]) && std::isfinite(error[i]) && cost[i] > 0 && error[i] > 0;
  };
  std::vector<bool> front(cost.size(), false);
  for (std::size_t i = 0; i < n; ++i) {
    if (!usable(i)) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < n && !dominated; ++j) {
      if (j == i || !usable(j)) continue;
      dominated =
          cost[j] <= cost[i] && error[j] <= error[i] && (cost[j] < cost[i] || error[j] < error[i]);
    }
    front[i] = !dominated;
  }
  return front;
}

}  // namespace clothcmp
