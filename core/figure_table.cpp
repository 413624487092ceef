#include "core/figure_table.h"

namespace clothcmp {

const Figure* find_figure(std::string_view name) {
  for (const Figure& f : kFigureTable) {
    if (f.name == name) return &f;
  }
  for (const OldFigureName& old : kOldFigureNames) {
    if (old.name == name) return &figure(old.figure);
  }
  return nullptr;
}

std::string_view current_figure_name(std::string_view name) {
  const Figure* f = find_figure(name);
  return f != nullptr ? f->name : name;
}

}  // namespace clothcmp
