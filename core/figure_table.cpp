#include "core/figure_table.h"

#include "core/text.h"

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

std::string shown_number(const FigureUnit& unit, double value) {
  return format_text("%.3g", unit.scale * value);
}

std::string shown_with_unit(const FigureUnit& unit, double value) {
  return shown_number(unit, value) + " " + std::string(unit.shown);
}

}  // namespace clothcmp
