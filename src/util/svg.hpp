// A minimal SVG writer for critter's figures: shapes in pixel coordinates (y down), a CSS style
// string per shape, text escaped for XML.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace critter {

class Svg {
 public:
  Svg(double width, double height);

  void rect(double x, double y, double width, double height, std::string_view style);
  void circle(double cx, double cy, double r, std::string_view style);
  void line(double x1, double y1, double x2, double y2, std::string_view style);
  void polyline(const std::vector<std::pair<double, double>>& points, std::string_view style);
  void text(double x, double y, std::string_view content, std::string_view style);

  // The complete document.
  std::string str() const;

 private:
  double width_;
  double height_;
  std::string body_;
};

// Escapes &, <, >, " and ' for XML text and attributes.
std::string xml_escape(std::string_view text);

}  // namespace critter
