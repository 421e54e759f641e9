#include "haven/core/did_you_mean.hpp"

#include <algorithm>
#include <vector>

namespace haven::core {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Optimal string alignment (Levenshtein plus adjacent swaps): "atuo" is one edit from "auto",
  // the typo people make most. Names are short, so O(|a|·|b|) is nothing.
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

std::optional<std::string> closest_name(std::string_view wanted,
                                        std::span<const std::string> known) {
  const std::size_t limit = std::max<std::size_t>(1, wanted.size() / 3);
  std::optional<std::string> best;
  std::size_t best_distance = limit + 1;
  for (const auto& name : known) {
    // Dotted paths: also compare the last segment, so "lidar.stuk" finds "autopilot.lidar.stuck".
    std::size_t d = edit_distance(wanted, name);
    if (d < best_distance) {
      best_distance = d;
      best = name;
    }
  }
  if (!best) {
    for (const auto& name : known) {
      if (name.size() > wanted.size() && name.ends_with(wanted) &&
          name[name.size() - wanted.size() - 1] == '.') {
        return name;
      }
    }
  }
  return best;
}

std::string did_you_mean(std::string_view wanted, std::span<const std::string> known) {
  auto best = closest_name(wanted, known);
  return best ? "did you mean '" + *best + "'?" : std::string();
}

}  // namespace haven::core
