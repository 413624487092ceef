#include "compare/draw/html.h"

#include <cstdint>

namespace clothcmp {
namespace {

constexpr const char* kStyle = R"(<style>
body{font-family:system-ui,"DejaVu Sans",sans-serif;margin:24px auto;max-width:1180px;
  padding:0 16px;color:#222;background:#fff}
h1{font-size:1.5em;margin-bottom:4px}
h2{border-bottom:1px solid #ccc;padding-bottom:4px;margin-top:32px}
h3{font-size:1.05em;margin-top:20px}
table{border-collapse:collapse;font-size:14px;margin:8px 0}
th,td{border:1px solid #ddd;padding:3px 8px;text-align:left;vertical-align:top}
table.keys th{background:#f6f6f6;white-space:nowrap}
table.data tr:first-child th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.failed{color:#b00020;font-weight:600}
td.ok{color:#1b7d1b}
pre{margin:0;font-size:12px;white-space:pre-wrap}
.cards{display:flex;flex-wrap:wrap;gap:12px;align-items:flex-start}
.card{border:1px solid #ddd;padding:6px 10px;flex:1 1 320px;max-width:560px}
.card h3{font-size:1em;margin:4px 0 6px}
.conclusion{border:2px solid #4a6fa5;border-radius:4px;padding:4px 14px;margin:12px 0}
.conclusion li{margin:2px 0}
.swatch{display:inline-block;width:12px;height:12px;margin-right:6px;border-radius:2px;
  vertical-align:-1px}
figure{margin:12px 0}
figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:14px;color:#444}
.plots{display:flex;flex-wrap:wrap;gap:12px}
svg.plot{max-width:100%;height:auto;font-size:12px;fill:#222}
svg.plot .title{font-size:14px;font-weight:600}
svg.plot .grid{stroke:#e4e4e4;stroke-width:1}
svg.plot .frame{fill:none;stroke:#888;stroke-width:1}
svg.plot .tick{fill:#444}
</style>
)";

}  // namespace

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string base64_encode(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = static_cast<std::uint8_t>(bytes[i]) << 16 |
                            static_cast<std::uint8_t>(bytes[i + 1]) << 8 |
                            static_cast<std::uint8_t>(bytes[i + 2]);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += kAlphabet[v >> 6 & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = static_cast<std::uint8_t>(bytes[i]) << 16;
    if (rest == 2) v |= static_cast<std::uint8_t>(bytes[i + 1]) << 8;
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += rest == 2 ? kAlphabet[v >> 6 & 63] : '=';
    out += '=';
  }
  return out;
}

std::string report_style() { return kStyle; }

std::string html_page(std::string_view title, std::string_view body, const PageShell& shell) {
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">";
  if (shell.spaced) {
    html +=
        "\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        "<title>" +
        html_escape(title) + "</title>\n";
  } else {
    html += "<head><meta charset=\"utf-8\"><title>" + html_escape(title) + "</title>";
  }
  html += shell.style;
  html += shell.spaced ? "</head>\n<body>\n" : "</head><body>\n";
  html += body;
  html += shell.spaced ? "</body>\n</html>\n" : "</body></html>\n";
  return html;
}

}  // namespace clothcmp
