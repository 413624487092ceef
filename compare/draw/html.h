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

// RFC 4648 base64 with padding.
std::string base64_encode(std::string_view bytes);

}  // namespace clothcmp
