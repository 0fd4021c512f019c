#pragma once
/// A small document model written both as Markdown and as a self-contained HTML page (images
/// referenced by relative path), for the reports of `dpslam compare` and `dpslam batch`.

#include <string>
#include <vector>

namespace dpslam {

class Report {
 public:
  explicit Report(std::string title) : title_(std::move(title)) {}
  void heading(const std::string& text, int level = 2);
  /// A paragraph of plain text (escaped in HTML; `code` spans marked with backquotes).
  void paragraph(const std::string& text);
  void bullets(const std::vector<std::string>& items);
  /// A table; the first row is the header.
  void table(const std::vector<std::vector<std::string>>& rows);
  void image(const std::string& relative_path, const std::string& alt);
  /// Preformatted text (configs, commands).
  void pre(const std::string& text);

  std::string markdown() const;
  std::string html() const;

  /// "&<>\"" escaped for HTML.
  static std::string escapeHtml(const std::string& s);

 private:
  struct Block {
    enum Kind { Heading, Paragraph, Bullets, Table, Image, Pre };
    explicit Block(Kind k) : kind(k) {}
    Kind kind;
    int level = 2;
    std::string text, alt;
    std::vector<std::string> items;
    std::vector<std::vector<std::string>> rows;
  };
  std::string title_;
  std::vector<Block> blocks_;
};

}  // namespace dpslam
