// report.cpp: the report model's Markdown and HTML writers.
#include "report.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <utility>

namespace cli::report {

namespace {

void check_row(const Table& t, const std::vector<Cell>& row) {
  if (row.size() != t.header().size())
    throw std::invalid_argument("report table '" + (t.header().empty() ? std::string() : t.header()[0]) +
                                "...': a row of " + std::to_string(row.size()) + " cells for " +
                                std::to_string(t.header().size()) + " columns");
}

// Markdown: backslash-escapes what would start markup or end a cell; `_` stays (intraword in CommonMark).
std::string md_text(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '\n') {
      o += ' ';
      continue;
    }
    if (c == '\\' || c == '|' || c == '*' || c == '[' || c == ']' || c == '<' || c == '>' || c == '`') o += '\\';
    o += c;
  }
  return o;
}

std::string md_url(const std::string& s) {
  std::string o;
  for (char c : s) o += c == ' ' ? "%20" : c == '(' ? "%28" : c == ')' ? "%29" : std::string(1, c);
  return o;
}

std::string md_cell(const Cell& c) {
  return c.image.empty() ? md_text(c.text) : "![" + md_text(c.text) + "](" + md_url(c.image) + ")";
}

std::string md_line(const std::vector<std::string>& cells) {
  std::string o = "|";
  for (const auto& c : cells) o += " " + c + " |";
  return o + "\n";
}

// Paragraph text: literal outside `code` spans (escaped for Markdown or HTML), spans kept as code.
template <class Text, class Code>
std::string spans(const std::string& s, Text text, Code code) {
  std::string o;
  size_t at = 0;
  while (at < s.size()) {
    const size_t open = s.find('`', at), close = open == std::string::npos ? open : s.find('`', open + 1);
    if (close == std::string::npos) {
      o += text(s.substr(at));
      break;
    }
    o += text(s.substr(at, open - at)) + code(s.substr(open + 1, close - open - 1));
    at = close + 1;
  }
  return o;
}

const char kStyle[] =
    "body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
    "td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}img{width:256px}";

}  // namespace

Table::Table(std::vector<std::string> header) : header_(std::move(header)) {}

void Table::add_row(std::vector<Cell> row) {
  check_row(*this, row);
  rows_.push_back(std::move(row));
}

Report& Report::heading(int level, std::string text) {
  blocks_.push_back({Block::kHeading, level, std::move(text)});
  return *this;
}

Report& Report::paragraph(std::string text) {
  blocks_.push_back({Block::kParagraph, 0, std::move(text)});
  return *this;
}

Report& Report::table(Table t) {
  blocks_.push_back({Block::kTable, 0, {}, std::move(t)});
  return *this;
}

std::string fixed(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string markdown_head(const Table& t) {
  std::vector<std::string> h;
  for (const auto& c : t.header()) h.push_back(md_text(c));
  std::string rule = "|";
  for (size_t i = 0; i < h.size(); ++i) rule += "---|";
  return md_line(h) + rule + "\n";
}

std::string markdown_row(const Table& t, const std::vector<Cell>& row) {
  check_row(t, row);
  std::vector<std::string> cells;
  for (const auto& c : row) cells.push_back(md_cell(c));
  return md_line(cells);
}

std::string to_markdown(const Report& r) {
  std::string o = "# " + md_text(r.title()) + "\n";
  for (const auto& b : r.blocks()) {
    o += "\n";
    if (b.kind == Block::kHeading) {
      o += std::string(b.level, '#') + " " + md_text(b.text) + "\n";
    } else if (b.kind == Block::kParagraph) {
      o += spans(b.text, md_text, [](const std::string& c) { return "`" + c + "`"; }) + "\n";
    } else {
      o += markdown_head(b.table);
      for (const auto& row : b.table.rows()) o += markdown_row(b.table, row);
    }
  }
  return o;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      case '\'':
        o += "&#39;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string to_html(const Report& r) {
  const std::string title = html_escape(r.title());
  std::string o = "<!doctype html><html><head><meta charset=\"utf-8\"><title>" + title + "</title><style>" + kStyle +
                  "</style></head><body>\n<h1>" + title + "</h1>\n";
  for (const auto& b : r.blocks()) {
    if (b.kind == Block::kHeading) {
      const std::string h = "h" + std::to_string(b.level);
      o += "<" + h + ">" + html_escape(b.text) + "</" + h + ">\n";
    } else if (b.kind == Block::kParagraph) {
      o += "<p>" +
           spans(b.text, html_escape, [](const std::string& c) { return "<code>" + html_escape(c) + "</code>"; }) +
           "</p>\n";
    } else {
      o += "<table>\n<tr>";
      for (const auto& c : b.table.header()) o += "<th>" + html_escape(c) + "</th>";
      o += "</tr>\n";
      for (const auto& row : b.table.rows()) {
        check_row(b.table, row);
        o += "<tr>";
        for (const auto& c : row)
          o += c.image.empty()
                   ? "<td>" + html_escape(c.text) + "</td>"
                   : "<td><img src=\"" + html_escape(c.image) + "\" alt=\"" + html_escape(c.text) + "\"></td>";
        o += "</tr>\n";
      }
      o += "</table>\n";
    }
  }
  return o + "</body></html>\n";
}

void write_files(const Report& r, const std::string& stem) {
  for (const auto& [ext, text] : {std::pair<const char*, std::string>{".md", to_markdown(r)}, {".html", to_html(r)}}) {
    const std::string path = stem + ext, tmp = path + ".tmp";
    {
      std::ofstream f(tmp, std::ios::binary);
      f << text;
      if (!(f.flush())) throw std::runtime_error("cannot write " + tmp);
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + tmp + " to " + path);
  }
}

}  // namespace cli::report
