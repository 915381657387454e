// test_cli_report.cpp: the CLI's report model (examples/cli/report.hpp): Markdown and HTML from one
// model, escaping in both, and the column-count check of table rows.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "report.hpp"

namespace {

using cli::report::Cell;
using cli::report::Report;
using cli::report::Table;

Report sample() {
  Report r("demo: long_dress");
  r.paragraph("Intro with `ply/<method>/frame.ply` code.");
  Table t({"method", "CD"});
  t.add_row({"SkiRT", cli::report::fixed(1.23456, 3)});
  t.add_row({"a | b <c> & \"d\"", "-"});
  r.table(std::move(t));
  r.heading(2, "Frames");
  Table f({"frame", "gt"});
  f.add_row({"0 front", Cell::img("images/gt frame(0).png", "gt [x]")});
  r.table(std::move(f));
  return r;
}

TEST(CliReport, MarkdownLayout) {
  EXPECT_EQ(cli::report::to_markdown(sample()),
            "# demo: long_dress\n"
            "\n"
            "Intro with `ply/<method>/frame.ply` code.\n"
            "\n"
            "| method | CD |\n"
            "|---|---|\n"
            "| SkiRT | 1.235 |\n"
            "| a \\| b \\<c\\> & \"d\" | - |\n"
            "\n"
            "## Frames\n"
            "\n"
            "| frame | gt |\n"
            "|---|---|\n"
            "| 0 front | ![gt \\[x\\]](images/gt%20frame%280%29.png) |\n");
}

TEST(CliReport, HtmlEscapes) {
  const std::string h = cli::report::to_html(sample());
  EXPECT_EQ(h.rfind("<!doctype html>", 0), 0u);
  EXPECT_NE(h.find("<title>demo: long_dress</title>"), std::string::npos);
  EXPECT_NE(h.find("<h1>demo: long_dress</h1>"), std::string::npos);
  EXPECT_NE(h.find("<p>Intro with <code>ply/&lt;method&gt;/frame.ply</code> code.</p>"), std::string::npos);
  EXPECT_NE(h.find("<tr><th>method</th><th>CD</th></tr>"), std::string::npos);
  EXPECT_NE(h.find("<tr><td>a | b &lt;c&gt; &amp; &quot;d&quot;</td><td>-</td></tr>"), std::string::npos);
  EXPECT_NE(h.find("<h2>Frames</h2>"), std::string::npos);
  EXPECT_NE(h.find("<td><img src=\"images/gt frame(0).png\" alt=\"gt [x]\"></td>"), std::string::npos);
  EXPECT_EQ(h.find("<c>"), std::string::npos);
  EXPECT_EQ(h.substr(h.size() - 15), "</body></html>\n");
  EXPECT_EQ(cli::report::html_escape("<a href='x'>&</a>"), "&lt;a href=&#39;x&#39;&gt;&amp;&lt;/a&gt;");
}

TEST(CliReport, RowsMustMatchTheHeader) {
  Table t({"a", "b", "c"});
  EXPECT_THROW(t.add_row({"1", "2"}), std::invalid_argument);
  EXPECT_THROW(t.add_row({"1", "2", "3", "4"}), std::invalid_argument);
  EXPECT_NO_THROW(t.add_row({"1", "2", "3"}));
  EXPECT_EQ(t.rows().size(), 1u);
  EXPECT_THROW(cli::report::markdown_row(t, {"1"}), std::invalid_argument);
  EXPECT_EQ(cli::report::markdown_head(t) + cli::report::markdown_row(t, {"1", "2", "3"}),
            "| a | b | c |\n|---|---|---|\n| 1 | 2 | 3 |\n");
}

TEST(CliReport, WritesBothFilesAtomically) {
  const auto dir = std::filesystem::temp_directory_path() / ("skirt_report_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string stem = (dir / "report").string();
  cli::report::write_files(sample(), stem);
  for (const char* ext : {".md", ".html"}) {
    std::ifstream f(stem + ext, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    EXPECT_EQ(ss.str(),
              ext == std::string(".md") ? cli::report::to_markdown(sample()) : cli::report::to_html(sample()));
    EXPECT_FALSE(std::filesystem::exists(stem + ext + ".tmp"));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
