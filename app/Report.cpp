#include "app/Report.h"

#include <sstream>

namespace dpslam {

void Report::heading(const std::string& text, int level) {
  Block b(Block::Heading);
  b.text = text;
  b.level = level;
  blocks_.push_back(b);
}

void Report::paragraph(const std::string& text) {
  Block b(Block::Paragraph);
  b.text = text;
  blocks_.push_back(b);
}

void Report::bullets(const std::vector<std::string>& items) {
  Block b(Block::Bullets);
  b.items = items;
  blocks_.push_back(b);
}

void Report::table(const std::vector<std::vector<std::string>>& rows) {
  Block b(Block::Table);
  b.rows = rows;
  blocks_.push_back(b);
}

void Report::image(const std::string& relative_path, const std::string& alt) {
  Block b(Block::Image);
  b.text = relative_path;
  b.alt = alt;
  blocks_.push_back(b);
}

void Report::pre(const std::string& text) {
  Block b(Block::Pre);
  b.text = text;
  blocks_.push_back(b);
}

std::string Report::escapeHtml(const std::string& s) {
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
      default:
        o += c;
    }
  }
  return o;
}

namespace {

// Backquoted spans become <code>; the rest is escaped.
std::string inlineHtml(const std::string& s) {
  std::string o;
  bool code = false;
  std::string run;
  for (char c : s) {
    if (c == '`') {
      o += Report::escapeHtml(run);
      run.clear();
      o += code ? "</code>" : "<code>";
      code = !code;
    } else {
      run += c;
    }
  }
  o += Report::escapeHtml(run);
  if (code) o += "</code>";
  return o;
}

std::string mdCell(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '|')
      o += "\\|";
    else if (c == '\n')
      o += ' ';
    else
      o += c;
  }
  return o;
}

}  // namespace

std::string Report::markdown() const {
  std::ostringstream os;
  os << "# " << title_ << "\n";
  for (const auto& b : blocks_) {
    os << "\n";
    switch (b.kind) {
      case Block::Heading:
        os << std::string(static_cast<std::size_t>(b.level), '#') << " " << b.text << "\n";
        break;
      case Block::Paragraph:
        os << b.text << "\n";
        break;
      case Block::Bullets:
        for (const auto& i : b.items) os << "- " << i << "\n";
        break;
      case Block::Table:
        for (std::size_t r = 0; r < b.rows.size(); ++r) {
          os << "|";
          for (const auto& c : b.rows[r]) os << " " << mdCell(c) << " |";
          os << "\n";
          if (r == 0) {
            os << "|";
            for (std::size_t c = 0; c < b.rows[0].size(); ++c) os << (c == 0 ? "---|" : "---:|");
            os << "\n";
          }
        }
        break;
      case Block::Image:
        os << "![" << b.alt << "](" << b.text << ")\n";
        break;
      case Block::Pre:
        os << "```\n" << b.text << (b.text.empty() || b.text.back() == '\n' ? "" : "\n") << "```\n";
        break;
    }
  }
  return os.str();
}

std::string Report::html() const {
  std::ostringstream os;
  os << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
     << escapeHtml(title_)
     << "</title>\n<style>\nbody{font-family:sans-serif;max-width:1200px;margin:2em auto;"
        "padding:0 1em;color:#222}\ntable{border-collapse:collapse;margin:1em 0}\n"
        "td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}\n"
        "td:first-child,th:first-child{text-align:left}\nth{background:#eee}\n"
        "pre{background:#f6f6f6;padding:8px;overflow-x:auto;font-size:85%}\n"
        "img{max-width:100%;border:1px solid #ddd}\n</style>\n</head>\n<body>\n<h1>"
     << escapeHtml(title_) << "</h1>\n";
  for (const auto& b : blocks_) {
    switch (b.kind) {
      case Block::Heading:
        os << "<h" << b.level << ">" << inlineHtml(b.text) << "</h" << b.level << ">\n";
        break;
      case Block::Paragraph:
        os << "<p>" << inlineHtml(b.text) << "</p>\n";
        break;
      case Block::Bullets:
        os << "<ul>\n";
        for (const auto& i : b.items) os << "<li>" << inlineHtml(i) << "</li>\n";
        os << "</ul>\n";
        break;
      case Block::Table:
        os << "<table>\n";
        for (std::size_t r = 0; r < b.rows.size(); ++r) {
          os << "<tr>";
          for (const auto& c : b.rows[r])
            os << (r == 0 ? "<th>" : "<td>") << inlineHtml(c) << (r == 0 ? "</th>" : "</td>");
          os << "</tr>\n";
        }
        os << "</table>\n";
        break;
      case Block::Image:
        os << "<p><img src=\"" << escapeHtml(b.text) << "\" alt=\"" << escapeHtml(b.alt)
           << "\"></p>\n";
        break;
      case Block::Pre:
        os << "<pre>" << escapeHtml(b.text) << "</pre>\n";
        break;
    }
  }
  os << "</body>\n</html>\n";
  return os.str();
}

}  // namespace dpslam
