#include "haven/report/html.hpp"

#include <fmt/format.h>

#include "haven/report/svg.hpp"

namespace haven::report {

HtmlPage::HtmlPage(std::string title) : title_(std::move(title)) {}

void HtmlPage::heading(std::string_view text, std::string_view id) {
  if (id.empty())
    body_ += fmt::format("<h2>{}</h2>\n", escape(text));
  else
    body_ += fmt::format("<h2 id=\"{}\">{}</h2>\n", escape(id), escape(text));
}

void HtmlPage::subheading(std::string_view text) {
  body_ += fmt::format("<h3>{}</h3>\n", escape(text));
}

void HtmlPage::paragraph(std::string_view text) {
  body_ += fmt::format("<p>{}</p>\n", escape(text));
}

void HtmlPage::figure(std::string_view svg, std::string_view caption) {
  body_ +=
      fmt::format("<figure>\n{}<figcaption>{}</figcaption>\n</figure>\n", svg, escape(caption));
}

void HtmlPage::table(const std::vector<std::string>& header,
                     const std::vector<std::vector<std::string>>& rows) {
  body_ += "<table>\n<tr>";
  for (const auto& h : header) body_ += fmt::format("<th>{}</th>", escape(h));
  body_ += "</tr>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (const auto& cell : row) body_ += fmt::format("<td>{}</td>", escape(cell));
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlPage::styled_table(const std::vector<std::string>& header,
                            const std::vector<std::vector<Cell>>& rows,
                            std::string_view table_class) {
  body_ += table_class.empty() ? std::string("<table>\n<tr>")
                               : fmt::format("<table class=\"{}\">\n<tr>", escape(table_class));
  for (const auto& h : header) body_ += fmt::format("<th>{}</th>", escape(h));
  body_ += "</tr>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (const auto& cell : row) {
      if (cell.css_class.empty())
        body_ += fmt::format("<td>{}</td>", escape(cell.text));
      else
        body_ += fmt::format("<td class=\"{}\">{}</td>", escape(cell.css_class), escape(cell.text));
    }
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlPage::preformatted(std::string_view text) {
  body_ += fmt::format("<pre>{}</pre>\n", escape(text));
}

void HtmlPage::markup(std::string_view trusted_html) { body_ += trusted_html; }

std::string HtmlPage::render() const {
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n"
      "<style>\nbody{{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}}\n"
      "table{{border-collapse:collapse;font-size:13px}}td,th{{border:1px solid #ccc;padding:2px "
      "6px}}\n"
      "th{{background:#eee}}figure{{margin:1em 0}}figcaption{{font-size:13px;color:#555}}\n"
      "pre{{background:#f4f4f4;padding:8px;font-size:12px;overflow-x:auto}}\n"
      ".scroll{{overflow-x:auto;max-width:100%}}.legend{{font-size:13px;list-style:none;"
      "padding:0}}.legend li{{display:inline-block;margin-right:1.2em}}\n"
      ".sw{{display:inline-block;width:22px;height:10px;margin-right:4px;vertical-align:middle;"
      "border:1px solid #888}}\n"
      "table.dm td{{text-align:center;padding:0 3px}}table.dm td.t{{text-align:left}}"
      "table.dm th.f{{writing-mode:vertical-rl;transform:rotate(180deg);font-weight:normal;"
      "font-size:11px;padding:4px 1px}}table.dm td.x{{background:#c0392b;color:#fff}}"
      "table.dm tr.off td{{color:#aaa}}\n"
      "td.rejected,td.not_applicable{{color:#c00}}td.chosen{{color:#080;font-weight:bold}}"
      "td.pruned{{color:#00c}}\n"
      "</style>\n</head>\n"
      "<body>\n<h1>{}</h1>\n{}</body>\n</html>\n",
      escape(title_), escape(title_), body_);
}

}  // namespace haven::report
