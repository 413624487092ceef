#pragma once
// HTML building blocks shared by every page clothcmp writes (the comparison report, the
// sweep, stability and regression pages).
#include <string>
#include <string_view>

namespace clothcmp {

// Text made safe inside HTML elements and quoted attribute values.
std::string html_escape(std::string_view text);

// The pages' <style> element, so that every page has the same look.
std::string report_style();

// How a page is put round its body.
struct PageShell {
  // The head's and body's tags each on a line of their own, with a viewport for small
  // screens (the comparison report's); else run together after the doctype's line.
  bool spaced = false;
  std::string style = report_style();  // the head's <style> element
};

// A whole page: doctype, head with `title` (escaped here) and the style, then `body`
// (HTML) inside <body>.
std::string html_page(std::string_view title, std::string_view body, const PageShell& shell = {});

// RFC 4648 base64 with padding.
std::string base64_encode(std::string_view bytes);

}  // namespace clothcmp
