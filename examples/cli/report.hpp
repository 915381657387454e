// report.hpp: one report model for the CLI (a title, then headings, paragraphs and tables whose cells are
// text or images) and its two writers, Markdown and HTML (escaped), so a report is built once and written
// in both formats. Paragraph text may hold `code` spans; table rows must have the header's column count.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace cli::report {

// A table cell: text, or an image (src) with `text` as its alt text.
struct Cell {
  std::string text, image;
  Cell(std::string t) : text(std::move(t)) {}  // NOLINT(google-explicit-constructor): rows read as lists
  Cell(const char* t) : text(t) {}             // NOLINT(google-explicit-constructor)
  static Cell img(std::string src, std::string alt) {
    Cell c(std::move(alt));
    c.image = std::move(src);
    return c;
  }
};

class Table {
 public:
  explicit Table(std::vector<std::string> header);
  // Throws std::invalid_argument when the row's cell count is not the header's.
  void add_row(std::vector<Cell> row);
  const std::vector<std::string>& header() const { return header_; }
  const std::vector<std::vector<Cell>>& rows() const { return rows_; }

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<Cell>> rows_;
};

struct Block {
  enum Kind { kHeading, kParagraph, kTable } kind;
  int level = 0;     // headings: 2 for a section (the title is level 1)
  std::string text;  // headings and paragraphs
  Table table{{}};
};

class Report {
 public:
  explicit Report(std::string title) : title_(std::move(title)) {}
  Report& heading(int level, std::string text);
  Report& paragraph(std::string text);
  Report& table(Table t);
  const std::string& title() const { return title_; }
  const std::vector<Block>& blocks() const { return blocks_; }

 private:
  std::string title_;
  std::vector<Block> blocks_;
};

// "%.<decimals>f" of v, for table cells.
std::string fixed(double v, int decimals);

std::string to_markdown(const Report& r);
std::string to_html(const Report& r);
// A Markdown table written row by row (as `skirt eval` does while it measures): the header and its rule,
// then one line per row (the row is checked against the header like Table::add_row).
std::string markdown_head(const Table& t);
std::string markdown_row(const Table& t, const std::vector<Cell>& row);
std::string html_escape(const std::string& s);

// Writes both formats next to each other: <stem>.md and <stem>.html, each through a temp file and rename.
void write_files(const Report& r, const std::string& stem);

}  // namespace cli::report
