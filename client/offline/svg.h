// A minimal SVG writer and the plot furniture (frames, ticks, legends) the
// report's figures share. Coordinates in px, y down.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace segfill::cli::svg {

// Text escaped for XML.
std::string Escape(const std::string& s);
// "%.3g"-style short number for labels.
std::string Num(double v, int digits = 3);

class Canvas {
 public:
  Canvas(double width, double height);
  void Line(double x1, double y1, double x2, double y2, const std::string& stroke,
            double width = 1.0, const std::string& dash = "");
  void Rect(double x, double y, double w, double h, const std::string& fill,
            const std::string& stroke = "none", double stroke_width = 1.0);
  void Circle(double x, double y, double r, const std::string& fill,
              const std::string& stroke = "none");
  // anchor: start, middle, end; rotate in degrees about (x, y)
  void Text(double x, double y, const std::string& text, double size = 12,
            const std::string& anchor = "start", double rotate = 0.0,
            const std::string& fill = "#222", bool bold = false);
  void Polyline(const std::vector<std::pair<double, double>>& points, const std::string& stroke,
                double width = 1.5, const std::string& dash = "");
  // marker k (circle, square, triangle, diamond, ...) centred at (x, y)
  void Marker(int k, double x, double y, double r, const std::string& fill);
  std::string Finish() const;
  double width() const { return width_; }
  double height() const { return height_; }

 private:
  double width_;
  double height_;
  std::string body_;
};

// A plot area in px mapping data [x_lo, x_hi] x [y_lo, y_hi].
struct Frame {
  double left, top, width, height;
  double x_lo, x_hi, y_lo, y_hi;
  double X(double v) const { return left + (v - x_lo) / (x_hi - x_lo) * width; }
  double Y(double v) const { return top + height - (v - y_lo) / (y_hi - y_lo) * height; }
};

// Round tick values covering [lo, hi], about target of them.
std::vector<double> NiceTicks(double lo, double hi, int target = 5);
// [lo, hi] widened to the nice ticks around it.
std::pair<double, double> NiceRange(double lo, double hi, int target = 5);

using Ticks = std::vector<std::pair<double, std::string>>;
Ticks NumberTicks(const std::vector<double>& values);

// Box, grid lines at the y ticks, tick labels and axis labels.
void DrawFrame(Canvas& c, const Frame& f, const Ticks& x_ticks, const Ticks& y_ticks,
               const std::string& x_label, const std::string& y_label, bool y_grid = true);

// A vertical ± whisker at x from value - sd to value + sd (data units); none for sd <= 0.
void Whisker(Canvas& c, const Frame& f, double x, double value, double sd);

struct LegendItem {
  std::string label;
  std::string color;
  int marker = -1;   // -1: a bar swatch
  std::string dash;  // line sample when marker >= 0 and dash set
};
// A legend box with its top-left corner at (x, y); returns its height.
double DrawLegend(Canvas& c, double x, double y, const std::vector<LegendItem>& items);

// Colour k of a colour-blind-safe palette (Okabe-Ito).
std::string SeriesColor(int k);
// Viridis at t in [0, 1].
std::string Viridis(double t);

}  // namespace segfill::cli::svg
