#include "offline/svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace segfill::cli::svg {
namespace {

std::string F(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", v);
  return buf;
}

}  // namespace

std::string Escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

std::string Num(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

Canvas::Canvas(double width, double height) : width_(width), height_(height) {}

void Canvas::Line(double x1, double y1, double x2, double y2, const std::string& stroke,
                  double width, const std::string& dash) {
  body_ += "<line x1=\"" + F(x1) + "\" y1=\"" + F(y1) + "\" x2=\"" + F(x2) + "\" y2=\"" + F(y2) +
           "\" stroke=\"" + stroke + "\" stroke-width=\"" + F(width) + "\"" +
           (dash.empty() ? "" : " stroke-dasharray=\"" + dash + "\"") + "/>\n";
}

void Canvas::Rect(double x, double y, double w, double h, const std::string& fill,
                  const std::string& stroke, double stroke_width) {
  body_ += "<rect x=\"" + F(x) + "\" y=\"" + F(y) + "\" width=\"" + F(w) + "\" height=\"" + F(h) +
           "\" fill=\"" + fill + "\" stroke=\"" + stroke + "\" stroke-width=\"" + F(stroke_width) +
           "\"/>\n";
}

void Canvas::Circle(double x, double y, double r, const std::string& fill,
                    const std::string& stroke) {
  body_ += "<circle cx=\"" + F(x) + "\" cy=\"" + F(y) + "\" r=\"" + F(r) + "\" fill=\"" + fill +
           "\" stroke=\"" + stroke + "\"/>\n";
}

void Canvas::Text(double x, double y, const std::string& text, double size,
                  const std::string& anchor, double rotate, const std::string& fill, bool bold) {
  body_ +=
      "<text x=\"" + F(x) + "\" y=\"" + F(y) + "\" font-size=\"" + F(size) + "\" text-anchor=\"" +
      anchor + "\" fill=\"" + fill + "\"" + (bold ? " font-weight=\"bold\"" : "") +
      (rotate != 0.0 ? " transform=\"rotate(" + F(rotate) + " " + F(x) + " " + F(y) + ")\"" : "") +
      ">" + Escape(text) + "</text>\n";
}

void Canvas::Polyline(const std::vector<std::pair<double, double>>& points,
                      const std::string& stroke, double width, const std::string& dash) {
  if (points.size() < 2) return;
  std::string pts;
  for (const auto& [x, y] : points) pts += F(x) + "," + F(y) + " ";
  body_ += "<polyline points=\"" + pts + "\" fill=\"none\" stroke=\"" + stroke +
           "\" stroke-width=\"" + F(width) + "\"" +
           (dash.empty() ? "" : " stroke-dasharray=\"" + dash + "\"") + "/>\n";
}

void Canvas::Marker(int k, double x, double y, double r, const std::string& fill) {
  const std::string style = "\" fill=\"" + fill + "\" stroke=\"#222\" stroke-width=\"0.8\"/>\n";
  switch (k % 4) {
    case 0:
      body_ += "<circle cx=\"" + F(x) + "\" cy=\"" + F(y) + "\" r=\"" + F(r) + style;
      break;
    case 1:
      body_ += "<rect x=\"" + F(x - r) + "\" y=\"" + F(y - r) + "\" width=\"" + F(2 * r) +
               "\" height=\"" + F(2 * r) + style;
      break;
    case 2:
      body_ += "<polygon points=\"" + F(x) + "," + F(y - 1.2 * r) + " " + F(x - 1.1 * r) + "," +
               F(y + 0.8 * r) + " " + F(x + 1.1 * r) + "," + F(y + 0.8 * r) + style;
      break;
    default:
      body_ += "<polygon points=\"" + F(x) + "," + F(y - 1.3 * r) + " " + F(x + 1.3 * r) + "," +
               F(y) + " " + F(x) + "," + F(y + 1.3 * r) + " " + F(x - 1.3 * r) + "," + F(y) + style;
  }
}

std::string Canvas::Finish() const {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + F(width_) + "\" height=\"" +
         F(height_) + "\" viewBox=\"0 0 " + F(width_) + " " + F(height_) +
         "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n<rect width=\"100%\" "
         "height=\"100%\" fill=\"white\"/>\n" +
         body_ + "</svg>\n";
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!(hi > lo)) hi = lo + 1.0;
  const double raw = (hi - lo) / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return ticks;
}

std::pair<double, double> NiceRange(double lo, double hi, int target) {
  if (!(hi > lo)) {
    lo -= 0.5;
    hi += 0.5;
  }
  const auto t = NiceTicks(lo, hi, target);
  const double step = t.size() >= 2 ? t[1] - t[0] : 1.0;
  return {std::floor(lo / step + 1e-9) * step, std::ceil(hi / step - 1e-9) * step};
}

Ticks NumberTicks(const std::vector<double>& values) {
  Ticks t;
  for (double v : values) t.emplace_back(v, Num(v, 4));
  return t;
}

void DrawFrame(Canvas& c, const Frame& f, const Ticks& x_ticks, const Ticks& y_ticks,
               const std::string& x_label, const std::string& y_label, bool y_grid) {
  for (const auto& [v, label] : y_ticks) {
    const double y = f.Y(v);
    if (y_grid) c.Line(f.left, y, f.left + f.width, y, "#dddddd", 0.8);
    c.Line(f.left - 4, y, f.left, y, "#222", 1.0);
    c.Text(f.left - 7, y + 4, label, 11, "end");
  }
  for (const auto& [v, label] : x_ticks) {
    const double x = f.X(v);
    c.Line(x, f.top + f.height, x, f.top + f.height + 4, "#222", 1.0);
    c.Text(x, f.top + f.height + 17, label, 11, "middle");
  }
  c.Rect(f.left, f.top, f.width, f.height, "none", "#222", 1.0);
  c.Text(f.left + f.width / 2, f.top + f.height + 36, x_label, 12, "middle");
  c.Text(f.left - 44, f.top + f.height / 2, y_label, 12, "middle", -90);
}

void Whisker(Canvas& c, const Frame& f, double x, double value, double sd) {
  if (!(sd > 0)) return;
  c.Line(x, f.Y(value - sd), x, f.Y(value + sd), "#222", 1.0);
  c.Line(x - 3, f.Y(value - sd), x + 3, f.Y(value - sd), "#222", 1.0);
  c.Line(x - 3, f.Y(value + sd), x + 3, f.Y(value + sd), "#222", 1.0);
}

double DrawLegend(Canvas& c, double x, double y, const std::vector<LegendItem>& items) {
  size_t longest = 0;
  for (const auto& it : items) longest = std::max(longest, it.label.size());
  const double row = 17;
  const double w = 34 + 6.6 * static_cast<double>(longest);
  const double h = 8 + row * static_cast<double>(items.size());
  c.Rect(x, y, w, h, "white", "#999", 0.8);
  for (size_t k = 0; k < items.size(); ++k) {
    const LegendItem& it = items[k];
    const double cy = y + 4 + row * (static_cast<double>(k) + 0.5);
    if (it.marker == -2) {
      c.Line(x + 5, cy, x + 25, cy, it.color, 1.4, it.dash);
    } else if (it.marker < 0) {
      c.Rect(x + 7, cy - 5, 16, 10, it.color, "#222", 0.6);
    } else {
      if (!it.dash.empty())
        c.Line(x + 5, cy, x + 25, cy, it.color, 1.6, it.dash == "-" ? "" : it.dash);
      c.Marker(it.marker, x + 15, cy, 4, it.color);
    }
    c.Text(x + 29, cy + 4, it.label, 11);
  }
  return h;
}

std::string SeriesColor(int k) {
  static const char* kColors[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                  "#E69F00", "#56B4E9", "#F0E442", "#000000"};
  return kColors[k % 8];
}

std::string Viridis(double t) {
  static const double kStops[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(static_cast<int>(t), 3);
  const double u = t - k;
  char buf[8];
  int rgb[3];
  for (int i = 0; i < 3; ++i) {
    rgb[i] = static_cast<int>(std::lround(kStops[k][i] + u * (kStops[k + 1][i] - kStops[k][i])));
  }
  std::snprintf(buf, sizeof(buf), "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
  return buf;
}

}  // namespace segfill::cli::svg
