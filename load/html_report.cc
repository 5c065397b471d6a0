#include "load/html_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace rotsync::load {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 220;
constexpr int kLeft = 64;  // room for y labels
constexpr int kRight = 16;
constexpr int kTop = 28;
constexpr int kBottom = 36;

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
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
        out += c;
    }
  }
  return out;
}

std::string num(double v, const char* format = "%.3g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string svg_open(const std::string& title) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(kWidth) +
         "\" height=\"" + std::to_string(kHeight) + "\" viewBox=\"0 0 " + std::to_string(kWidth) +
         " " + std::to_string(kHeight) + "\" role=\"img\"><title>" + escape(title) +
         "</title><text x=\"" + std::to_string(kLeft) +
         "\" y=\"18\" class=\"t\">" + escape(title) + "</text>";
}

std::string si(double v);

// Axes with the y range [0, y_max] and x labels given by the caller.
std::string axes(double y_max, const std::string& y_unit) {
  const int x0 = kLeft, x1 = kWidth - kRight, y0 = kHeight - kBottom, y1 = kTop;
  std::string s = "<path d=\"M" + std::to_string(x0) + " " + std::to_string(y1) + " V" +
                  std::to_string(y0) + " H" + std::to_string(x1) + "\" class=\"ax\"/>";
  for (int i = 0; i <= 4; ++i) {
    const double v = y_max * i / 4;
    const double y = y0 - (y0 - y1) * i / 4.0;
    s += "<text x=\"" + std::to_string(x0 - 6) + "\" y=\"" + num(y + 4, "%.1f") +
         "\" class=\"l\" text-anchor=\"end\">" + si(v) + "</text>";
    if (i > 0) {
      s += "<path d=\"M" + std::to_string(x0) + " " + num(y, "%.1f") + " H" + std::to_string(x1) +
           "\" class=\"grid\"/>";
    }
  }
  s += "<text x=\"8\" y=\"" + std::to_string(kTop - 8) + "\" class=\"l\">" + escape(y_unit) +
       "</text>";
  return s;
}

// 1500 -> "1.5k", 4400000 -> "4.4M": axis labels stay short.
std::string si(double v) {
  if (v >= 1e9) return num(v / 1e9, "%.3g") + "G";
  if (v >= 1e6) return num(v / 1e6, "%.3g") + "M";
  if (v >= 1e4) return num(v / 1e3, "%.3g") + "k";
  return num(v, "%.4g");
}

double nice_max(double v) {
  if (!(v > 0)) return 1;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (v <= m * p) return m * p;
  }
  return 10 * p;
}

std::string line_chart(const std::string& title, const std::string& unit,
                       const std::vector<SeriesPoint>& series,
                       const std::function<double(const SeriesPoint&)>& value) {
  std::string s = svg_open(title);
  if (series.empty()) return s + "<text x=\"200\" y=\"110\" class=\"l\">no data</text></svg>";
  double top = 0;
  for (const SeriesPoint& p : series) top = std::max(top, value(p));
  top = nice_max(top);
  s += axes(top, unit);
  const double t_max = std::max(series.back().t_s, 1e-9);
  const int x0 = kLeft, x1 = kWidth - kRight, y0 = kHeight - kBottom, y1 = kTop;
  std::string points;
  for (const SeriesPoint& p : series) {
    const double x = x0 + (x1 - x0) * p.t_s / t_max;
    const double y = y0 - (y0 - y1) * value(p) / top;
    points += num(x, "%.1f") + "," + num(y, "%.1f") + " ";
  }
  s += "<polyline points=\"" + points + "\" class=\"line\"/>";
  for (int i = 0; i <= 4; ++i) {
    const double x = x0 + (x1 - x0) * i / 4.0;
    s += "<text x=\"" + num(x, "%.1f") + "\" y=\"" + std::to_string(y0 + 16) +
         "\" class=\"l\" text-anchor=\"middle\">" + num(t_max * i / 4, "%.3g") + " s</text>";
  }
  return s + "</svg>";
}

// Log-spaced bins between the histogram's min and max (at least 1 us), so
// both the body and a long tail stay visible.
std::string histogram_chart(const std::string& title, const Histogram& h) {
  std::string s = svg_open(title);
  if (h.empty()) return s + "<text x=\"200\" y=\"110\" class=\"l\">no samples</text></svg>";
  constexpr int kBins = 48;
  const double lo = std::log(std::max<double>(1.0, static_cast<double>(h.min())));
  const double hi = std::max(lo + 1e-9, std::log(std::max<double>(1.0, static_cast<double>(h.max()))));
  std::vector<double> counts(kBins, 0);
  for (const Histogram::Bucket& b : h.buckets()) {
    const double mid = std::max(1.0, static_cast<double>(b.low) +
                                         static_cast<double>(b.high - b.low) / 2.0);
    int bin = static_cast<int>((std::log(mid) - lo) / (hi - lo) * kBins);
    bin = std::clamp(bin, 0, kBins - 1);
    counts[static_cast<std::size_t>(bin)] += static_cast<double>(b.count);
  }
  const double top = nice_max(*std::max_element(counts.begin(), counts.end()));
  s += axes(top, "count");
  const int x0 = kLeft, x1 = kWidth - kRight, y0 = kHeight - kBottom, y1 = kTop;
  const double w = static_cast<double>(x1 - x0) / kBins;
  for (int i = 0; i < kBins; ++i) {
    const double c = counts[static_cast<std::size_t>(i)];
    if (c <= 0) continue;
    const double bar = (y0 - y1) * c / top;
    const double edge_lo_ms = std::exp(lo + (hi - lo) * i / kBins) / 1000.0;
    const double edge_hi_ms = std::exp(lo + (hi - lo) * (i + 1) / kBins) / 1000.0;
    s += "<rect x=\"" + num(x0 + w * i + 0.5, "%.1f") + "\" y=\"" + num(y0 - bar, "%.1f") +
         "\" width=\"" + num(std::max(w - 1, 1.0), "%.1f") + "\" height=\"" + num(bar, "%.1f") +
         "\" class=\"bar\"><title>" + num(edge_lo_ms) + " - " + num(edge_hi_ms) + " ms: " +
         num(c, "%.0f") + "</title></rect>";
  }
  for (int i = 0; i <= 4; ++i) {
    const double x = x0 + (x1 - x0) * i / 4.0;
    const double ms = std::exp(lo + (hi - lo) * i / 4) / 1000.0;
    s += "<text x=\"" + num(x, "%.1f") + "\" y=\"" + std::to_string(y0 + 16) +
         "\" class=\"l\" text-anchor=\"middle\">" + num(ms) + " ms</text>";
  }
  s += "<text x=\"" + std::to_string(x1) + "\" y=\"" + std::to_string(kHeight - 4) +
       "\" class=\"l\" text-anchor=\"end\">log scale</text>";
  return s + "</svg>";
}

std::string percentile_row(const char* name, const Histogram& h) {
  std::string row = "<tr><th>" + std::string(name) + "</th>";
  for (double p : {50.0, 90.0, 99.0, 99.9}) row += "<td>" + num(us_to_ms(h.percentile(p)), "%.3f") + "</td>";
  row += "<td>" + num(us_to_ms(h.max()), "%.3f") + "</td><td>" + std::to_string(h.count()) +
         "</td></tr>";
  return row;
}

double per_s(std::uint64_t n, double s) { return s > 0 ? static_cast<double>(n) / s : 0.0; }

}  // namespace

std::string to_html(const Report& r) {
  const LoadOptions& c = r.config;
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<title>rotsync-load report</title><style>"
      "body{font:14px system-ui,sans-serif;margin:24px;color:#222;max-width:1340px}"
      "table{border-collapse:collapse;margin:8px 0 16px}"
      "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
      "th{background:#f3f3f3;text-align:left}"
      ".charts{display:flex;flex-wrap:wrap;gap:12px}"
      "svg{border:1px solid #ddd;background:#fff}"
      ".t{font-weight:600;font-size:13px}.l{font-size:11px;fill:#555}"
      ".ax{stroke:#333;fill:none}.grid{stroke:#eee}"
      ".line{stroke:#1f77b4;stroke-width:2;fill:none}.bar{fill:#1f77b4}"
      "</style></head><body>\n<h1>rotsync-load</h1>\n";
  h += "<p>" + std::to_string(r.rooms) + " room(s) x " +
       std::to_string(r.rooms ? r.objects / r.rooms : 0) + " objects (" +
       std::to_string(r.turning_objects) + " turning), " + std::to_string(r.subscribers) +
       " subscribers on " + std::to_string(c.connections) + " connection(s), " + num(r.tick_hz) +
       " Hz, " + num(c.push_rate) + " pushes/s via " + push_mode_name(c.push_mode) + "; " +
       num(r.duration_s, "%.2f") + " s measured after " + num(c.warmup_s, "%.2f") +
       " s warm-up, server " + escape(c.server) + ".</p>\n";
  h += "<table><tr><th>frames/s (all)</th><td>" + num(r.frames_per_second(), "%.1f") +
       "</td></tr><tr><th>frames/s per subscriber, mean / min</th><td>" +
       num(r.fps_per_subscriber_mean(), "%.2f") + " / " + num(r.fps_per_subscriber_min(), "%.2f") +
       "</td></tr><tr><th>object updates/s</th><td>" + num(r.object_updates_per_second(), "%.0f") +
       "</td></tr><tr><th>bytes/s</th><td>" + num(r.bytes_per_second(), "%.0f") +
       "</td></tr><tr><th>pushes sent / seen moving</th><td>" + std::to_string(r.pushes_sent) +
       " / " + std::to_string(r.pushes_visible) + "</td></tr><tr><th>missed ticks (server)</th><td>" +
       (r.server ? num(r.server->missed_ticks, "%.0f") : std::string("not scraped")) +
       "</td></tr><tr><th>errors</th><td>" + std::to_string(r.error_count()) + "</td></tr></table>\n";
  if (!r.errors.empty()) {
    h += "<table><tr><th>status</th><th>count</th></tr>";
    for (const auto& [code, count] : r.errors) {
      h += "<tr><th>" + escape(code) + "</th><td>" + std::to_string(count) + "</td></tr>";
    }
    h += "</table>\n";
  }
  h += "<table><tr><th>ms</th><th>p50</th><th>p90</th><th>p99</th><th>p99.9</th><th>max</th>"
       "<th>n</th></tr>" +
       percentile_row("frame gap", r.gap) + percentile_row("push-to-visible", r.push_to_visible) +
       percentile_row("staleness", r.staleness) + "</table>\n";
  h += "<h2>Per second</h2><div class=\"charts\">\n";
  h += line_chart("Frames per second (all subscribers)", "frames/s", r.series,
                  [](const SeriesPoint& p) { return per_s(p.frames, p.interval_s); });
  h += line_chart("Object updates per second", "updates/s", r.series,
                  [](const SeriesPoint& p) { return per_s(p.object_updates, p.interval_s); });
  h += line_chart("p99 frame gap", "ms", r.series,
                  [](const SeriesPoint& p) { return p.gap_p99_ms; });
  h += line_chart("p99 push-to-visible", "ms", r.series,
                  [](const SeriesPoint& p) { return p.push_to_visible_p99_ms; });
  h += line_chart("p99 staleness", "ms", r.series,
                  [](const SeriesPoint& p) { return p.staleness_p99_ms; });
  h += line_chart("Bytes per second", "B/s", r.series,
                  [](const SeriesPoint& p) { return per_s(p.bytes, p.interval_s); });
  h += "</div>\n<h2>Distributions</h2><div class=\"charts\">\n";
  h += histogram_chart("Frame gap", r.gap);
  h += histogram_chart("Push-to-visible", r.push_to_visible);
  h += histogram_chart("Staleness", r.staleness);
  h += "</div>\n</body></html>\n";
  return h;
}

}  // namespace rotsync::load
