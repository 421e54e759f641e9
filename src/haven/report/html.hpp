#pragma once
// One self-contained HTML page: inline CSS, inline SVG figures, no script and no external
// resource, so the file opens anywhere, offline, and the same inputs give the same bytes.
#include <string>
#include <string_view>
#include <vector>

namespace haven::report {

// A table cell with an optional CSS class of the page's style sheet (e.g. a verdict colour).
struct Cell {
  std::string text;
  std::string css_class;
};

class HtmlPage {
 public:
  explicit HtmlPage(std::string title);

  void heading(std::string_view text, std::string_view id = "");  // a new section (h2)
  void subheading(std::string_view text);                         // h3
  void paragraph(std::string_view text);                          // escaped text
  void figure(std::string_view svg, std::string_view caption);    // svg is trusted markup
  void table(const std::vector<std::string>& header,
             const std::vector<std::vector<std::string>>& rows);
  // Rows of cells with classes; `table_class` names the table's own class (may be empty).
  void styled_table(const std::vector<std::string>& header,
                    const std::vector<std::vector<Cell>>& rows, std::string_view table_class = "");
  // Monospace block (e.g. a D-matrix or a search tree listing), escaped.
  void preformatted(std::string_view text);
  // Markup built by this module's drawing code (every text in it already escaped).
  void markup(std::string_view trusted_html);

  std::string render() const;

 private:
  std::string title_;
  std::string body_;
};

}  // namespace haven::report
