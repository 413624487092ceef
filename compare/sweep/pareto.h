#pragma once
// The Pareto front of cost against error (docs/sweep.md, "The verdict").
#include <span>
#include <vector>

namespace clothcmp {

// True for each point no other point dominates (no more costly and no less accurate,
// better in one). Points with a non-finite or non-positive value are never on it and never
// dominate.
std::vector<bool> pareto_front(std::span<const double> cost, std::span<const double> error);

}  // namespace clothcmp
