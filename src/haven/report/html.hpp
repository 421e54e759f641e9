#pragma once
// One self-contained HTML page: inline CSS, inline SVG figures, no script and no external
// resource, so the file opens anywhere, offline, and the same inputs give the same bytes.
#include <string>
#include <string_view>
#include <vector>

namespace haven::report {

class HtmlPage {
 public:
  explicit HtmlPage(std::string title);

  void heading(std::string_view text);                          // a new section (h2)
  void paragraph(std::string_view text);                        // escaped text
  void figure(std::string_view svg, std::string_view caption);  // svg is trusted markup
  void table(const std::vector<std::string>& header,
             const std::vector<std::vector<std::string>>& rows);
  // Monospace block (e.g. a D-matrix or a search tree listing), escaped.
  void preformatted(std::string_view text);

  std::string render() const;

 private:
  std::string title_;
  std::string body_;
};

}  // namespace haven::report
