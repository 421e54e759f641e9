#include "haven/report/dmatrix.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "haven/report/svg.hpp"

namespace haven::report {

DMatrixTable dmatrix_table(const fml::CompiledModel& model, std::string_view mode,
                           std::size_t max_tests, std::size_t max_faults) {
  DMatrixTable out;
  std::size_t m = model.mode_index(std::string(mode));
  if (m == fml::kNone || m >= model.matrices.size()) {
    if (model.matrices.empty()) return out;
    m = 0;
  }
  const fml::ModeMatrix& matrix = model.matrices[m];
  out.mode = matrix.mode;
  const std::size_t tests = std::min(model.tests.size(), max_tests);
  const std::size_t faults = std::min(model.faults.size(), max_faults);
  out.tests_left_out = model.tests.size() - tests;
  out.faults_left_out = model.faults.size() - faults;

  std::string html = "<table class=\"dm\">\n<tr><th>test \\ fault</th>";
  for (std::size_t f = 0; f < faults; ++f)
    html += fmt::format("<th class=\"f\">{}</th>", escape(model.faults[f].id));
  html += "<th>detects</th></tr>\n";
  for (std::size_t t = 0; t < tests; ++t) {
    const bool observable = t < matrix.observable.size() && matrix.observable[t];
    const bool has_row = t < matrix.cover.size();
    const auto& info = model.tests[t];
    html += observable ? "<tr>" : "<tr class=\"off\">";
    std::string name = info.id;
    if (info.active) name += " (AD)";
    if (!observable) name += " (not in this mode)";
    html += fmt::format("<td class=\"t\">{}</td>", escape(name));
    std::size_t detects = 0;
    for (std::size_t f = 0; f < model.faults.size(); ++f) {
      const bool bit = has_row && f < matrix.cover[t].size() && matrix.cover[t].test(f);
      if (bit) ++detects;
      if (f < faults) html += bit ? "<td class=\"x\">1</td>" : "<td></td>";
    }
    html += fmt::format("<td>{}</td></tr>\n", detects);
  }
  html += "</table>\n";
  out.html = std::move(html);
  return out;
}

}  // namespace haven::report
