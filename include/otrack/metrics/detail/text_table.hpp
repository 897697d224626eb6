#pragma once
// Plain-text tables with aligned columns, for the metric summaries (no formatting library:
// the headers must stay usable with the library's own dependencies).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace otrack::detail {

// v with `decimals` decimals; "-" for NaN (no value), "inf" for infinities.
inline std::string fixed_text(double v, int decimals) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// v with `digits` significant digits (for messages: "0.712", "1.25e-05").
inline std::string general_text(double v, int digits = 4) {
  if (std::isnan(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// Rows of cells; the first column left-aligned (names), the others right-aligned (numbers).
class TextTable {
 public:
  explicit TextTable(std::vector<std::string> header) : rows_{std::move(header)} {}

  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }

  [[nodiscard]] std::string str() const {
    std::vector<std::size_t> width;
    for (const auto& row : rows_) {
      if (width.size() < row.size()) width.resize(row.size(), 0);
      for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    }
    std::string out;
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      const auto& row = rows_[r];
      std::string line;
      for (std::size_t c = 0; c < row.size(); ++c) {
        const std::size_t pad = width[c] - row[c].size();
        if (c == 0) {
          line += row[c];
          line.append(pad, ' ');
        } else {
          line.append(2 + pad, ' ');
          line += row[c];
        }
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      out += line;
      out += '\n';
      if (r == 0) {  // a rule under the header
        std::size_t total = 0;
        for (std::size_t c = 0; c < width.size(); ++c) total += width[c] + (c == 0 ? 0 : 2);
        out.append(total, '-');
        out += '\n';
      }
    }
    return out;
  }

 private:
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace otrack::detail
