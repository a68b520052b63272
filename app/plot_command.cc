// hydra-rt plot EVENTS.jsonl --out episode.png [--width W] [--height H]
//
// Draws a `run --events` replay (io/event_json.h) like the HYDRA paper's
// relabeling figure: on top the mode timeline over ticks (the policy's mode
// and the executed one as sparse/dense bands, latches, releases and
// rejections marked), below the end-effector path in its x-y and x-z
// projections, coloured by the executed mode, with the latched waypoints.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/cli.h"
#include "app/commands.h"
#include "io/event_json.h"

namespace hydra::tools {
namespace {

// Colours (BGR): matplotlib's tab10 blue, orange, green, red, purple, grey.
const cv::Scalar kSparse(180, 119, 31), kDense(14, 127, 255), kLatch(44, 160, 44),
    kRelease(40, 39, 214), kRejection(189, 103, 148), kHold(127, 127, 127), kInk(40, 40, 40),
    kGrid(225, 225, 225), kWhite(255, 255, 255), kObject(75, 86, 140);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Scalar ExecutedColour(const std::string& executed) {
  return executed == "waypoint" ? kSparse : executed == "dense" ? kDense : kHold;
}

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& colour,
          double align = 0.0) {  // align: 0 left, 0.5 centre, 1 right of `at`
  int base = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &base);
  cv::putText(img, s, {at.x - static_cast<int>(align * size.width), at.y}, kFont, scale, colour, 1,
              cv::LINE_AA);
}

std::string Format(double v, double step) {
  char buf[32];
  const int digits = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buf, sizeof buf, "%.*f", digits, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

double NiceStep(double range, int target) {
  const double raw = range / target, p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (raw <= m * p) return m * p;
  return 10 * p;
}

// A plot area mapping data (x right, y up) onto a pixel rectangle.
struct Axes {
  cv::Rect r;
  double x0, x1, y0, y1;
  cv::Point Map(double x, double y) const {
    return {r.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * r.width)),
            r.y + r.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * r.height))};
  }
};

// Frame, grid, tick labels and axis titles; `y_ticks` false for the timeline.
void DrawAxes(cv::Mat& img, const Axes& a, const std::string& x_title, const std::string& y_title,
              bool y_ticks) {
  const double xs = NiceStep(a.x1 - a.x0, 6), ys = NiceStep(a.y1 - a.y0, 5);
  for (double x = std::ceil(a.x0 / xs) * xs; x <= a.x1 + 1e-9; x += xs) {
    const cv::Point p = a.Map(x, a.y0);
    if (y_ticks) cv::line(img, {p.x, a.r.y}, p, kGrid, 1);
    cv::line(img, p, {p.x, p.y + 5}, kInk, 1);
    Text(img, Format(x, xs), {p.x, p.y + 20}, 0.45, kInk, 0.5);
  }
  if (y_ticks) {
    for (double y = std::ceil(a.y0 / ys) * ys; y <= a.y1 + 1e-9; y += ys) {
      const cv::Point p = a.Map(a.x0, y);
      cv::line(img, p, {a.r.x + a.r.width, p.y}, kGrid, 1);
      cv::line(img, {p.x - 5, p.y}, p, kInk, 1);
      Text(img, Format(y, ys), {p.x - 8, p.y + 5}, 0.45, kInk, 1.0);
    }
  }
  cv::rectangle(img, a.r, kInk, 1);
  Text(img, x_title, {a.r.x + a.r.width / 2, a.r.y + a.r.height + 42}, 0.5, kInk, 0.5);
  if (!y_title.empty()) Text(img, y_title, {a.r.x, a.r.y - 8}, 0.5, kInk);
}

// Data bounds padded by 8% and widened so both axes use the same metres per pixel.
Axes EqualAspect(const cv::Rect& r, double x0, double x1, double y0, double y1) {
  double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  double w = std::max(x1 - x0, 1e-3) * 1.16, h = std::max(y1 - y0, 1e-3) * 1.16;
  const double per_px = std::max(w / r.width, h / r.height);
  w = per_px * r.width;
  h = per_px * r.height;
  return {r, cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2};
}

void DrawTimeline(cv::Mat& img, const cv::Rect& r, const std::vector<EventLine>& events) {
  const double t0 = events.front().tick, t1 = events.back().tick + 1;
  const Axes a{r, t0, t1, 0, 2};
  const int row_h = r.height / 2;
  for (size_t i = 0; i < events.size(); ++i) {
    const EventLine& e = events[i];
    const double next = i + 1 < events.size() ? events[i + 1].tick : t1;
    const int x = a.Map(e.tick, 0).x, x_end = a.Map(next, 0).x;
    cv::rectangle(img, cv::Rect(x, r.y + 1, std::max(1, x_end - x), row_h - 2),
                  e.policy_sparse ? kSparse : kDense, cv::FILLED);
    cv::rectangle(img, cv::Rect(x, r.y + row_h + 1, std::max(1, x_end - x), row_h - 2),
                  ExecutedColour(e.executed), cv::FILLED);
    const int centre = (x + x_end) / 2;
    if (e.rejected)
      cv::drawMarker(img, {centre, r.y + row_h + row_h / 2}, kRejection, cv::MARKER_TILTED_CROSS,
                     12, 2, cv::LINE_AA);
    if (e.latched_now)
      cv::drawMarker(img, {x, r.y + r.height + 12}, kLatch, cv::MARKER_TRIANGLE_UP, 14, 2,
                     cv::LINE_AA);
    if (!e.release.empty()) {
      cv::drawMarker(img, {x, r.y - 10}, kRelease, cv::MARKER_TRIANGLE_DOWN, 14, 2, cv::LINE_AA);
      Text(img, e.release.substr(0, 1), {x, r.y - 20}, 0.4, kRelease, 0.5);
    }
  }
  cv::line(img, {r.x, r.y + row_h}, {r.x + r.width, r.y + row_h}, kWhite, 2);
  DrawAxes(img, {cv::Rect(r.x, r.y, r.width, r.height + 14), t0, t1, 0, 2}, "tick", "", false);
  Text(img, "policy", {r.x - 8, r.y + row_h / 2 + 5}, 0.5, kInk, 1.0);
  Text(img, "executed", {r.x - 8, r.y + row_h + row_h / 2 + 5}, 0.5, kInk, 1.0);
}

void DrawPath(cv::Mat& img, const cv::Rect& r, const std::vector<EventLine>& events, int i, int j,
              const std::string& title) {
  const auto c = [](const std::array<double, 3>& p, int k) { return p[k]; };
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const EventLine& e : events) {
    for (const std::array<double, 3>* p :
         {&e.eef, e.has_waypoint ? &e.waypoint : nullptr, e.has_object ? &e.object : nullptr}) {
      if (!p) continue;
      lo[0] = std::min(lo[0], c(*p, i)), hi[0] = std::max(hi[0], c(*p, i));
      lo[1] = std::min(lo[1], c(*p, j)), hi[1] = std::max(hi[1], c(*p, j));
    }
  }
  const Axes a = EqualAspect(r, lo[0], hi[0], lo[1], hi[1]);
  const char* names = "xyz";
  DrawAxes(img, a, std::string(1, names[i]) + " (m)",
           title + " (" + names[j] + " over " + names[i] + ", m)", true);
  const auto map = [&](const std::array<double, 3>& p) { return a.Map(c(p, i), c(p, j)); };
  for (size_t k = 0; k + 1 < events.size(); ++k) {
    if (events[k].has_object && events[k + 1].has_object)
      cv::line(img, map(events[k].object), map(events[k + 1].object), kObject, 2, cv::LINE_AA);
  }
  if (events.front().has_object)
    cv::drawMarker(img, map(events.front().object), kObject, cv::MARKER_STAR, 16, 2, cv::LINE_AA);
  if (events.back().has_object) cv::circle(img, map(events.back().object), 6, kObject, cv::FILLED);
  for (size_t k = 0; k + 1 < events.size(); ++k)
    cv::line(img, map(events[k].eef), map(events[k + 1].eef), ExecutedColour(events[k].executed), 3,
             cv::LINE_AA);
  for (const EventLine& e : events) {
    if (e.rejected) cv::drawMarker(img, map(e.eef), kRejection, cv::MARKER_TILTED_CROSS, 9, 1);
    if (!e.latched_now) continue;
    cv::line(img, map(e.eef), map(e.waypoint), kLatch, 1, cv::LINE_AA);
    cv::drawMarker(img, map(e.eef), kLatch, cv::MARKER_TRIANGLE_UP, 12, 2, cv::LINE_AA);
    cv::drawMarker(img, map(e.waypoint), kLatch, cv::MARKER_DIAMOND, 16, 2, cv::LINE_AA);
  }
  cv::circle(img, map(events.front().eef), 6, kInk, 2, cv::LINE_AA);
  cv::drawMarker(img, map(events.back().eef), kInk, cv::MARKER_SQUARE, 11, 2);
}

// Returns the baseline of its last row.
int DrawLegend(cv::Mat& img, cv::Point at) {
  struct Item {
    const char* label;
    cv::Scalar colour;
    int marker;  // -1: a filled band
  };
  const Item items[] = {
      {"sparse / waypoint", kSparse, -1},
      {"dense", kDense, -1},
      {"hold", kHold, -1},
      {"latch (waypoint: diamond)", kLatch, cv::MARKER_TRIANGLE_UP},
      {"release (r/t/u: reached/timeout/unsafe)", kRelease, cv::MARKER_TRIANGLE_DOWN},
      {"rejected latch", kRejection, cv::MARKER_TILTED_CROSS},
      {"object path (sim): start *, end dot", kObject, cv::MARKER_STAR},
      {"path start o, end []", kInk, cv::MARKER_SQUARE}};
  const int x0 = at.x;
  for (const Item& it : items) {
    int base = 0;
    const int width = 28 + cv::getTextSize(it.label, kFont, 0.45, 1, &base).width;
    if (at.x > x0 && at.x + width > img.cols - 10) at = {x0, at.y + 22};  // wrap
    if (it.marker < 0)
      cv::rectangle(img, cv::Rect(at.x, at.y - 10, 22, 12), it.colour, cv::FILLED);
    else
      cv::drawMarker(img, {at.x + 11, at.y - 4}, it.colour, it.marker, 12, 2, cv::LINE_AA);
    Text(img, it.label, {at.x + 28, at.y}, 0.45, kInk);
    at.x += width + 18;
  }
  return at.y;
}

struct PlotArgs {
  std::string events, out;
  int width = 1200, height = 900;
};

int Plot(const PlotArgs& args) {
  std::vector<EventLine> events;
  Status s = ReadEventLines(args.events, &events);
  if (!s.ok()) {
    std::fprintf(stderr, "plot: %s\n", s.message().c_str());
    return 2;
  }
  int latches = 0, releases = 0, rejections = 0;
  for (const EventLine& e : events) {
    latches += e.latched_now;
    releases += !e.release.empty();
    rejections += e.rejected;
  }
  const int w = args.width, h = args.height;
  cv::Mat img(h, w, CV_8UC3, kWhite);
  const std::string title = args.events + ": " + std::to_string(events.size()) + " ticks, " +
                            std::to_string(latches) + " latches, " + std::to_string(releases) +
                            " releases, " + std::to_string(rejections) + " rejected latches";
  Text(img, title, {w / 2, 30}, 0.6, kInk, 0.5);
  const int timeline_top = DrawLegend(img, {20, 58}) + 52;
  const int left = 95, right = 25, gap = 80;
  DrawTimeline(img, cv::Rect(left, timeline_top, w - left - right, h / 7), events);
  const int top = timeline_top + h / 7 + 95, panel_w = (w - left - right - gap) / 2;
  const cv::Rect xy(left, top, panel_w, h - top - 60);
  DrawPath(img, xy, events, 0, 1, "top view");
  DrawPath(img, cv::Rect(left + panel_w + gap, top, panel_w, xy.height), events, 0, 2, "side view");
  try {
    if (!cv::imwrite(args.out, img)) {
      std::fprintf(stderr, "plot: cannot write %s\n", args.out.c_str());
      return 2;
    }
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "plot: cannot write %s: %s\n", args.out.c_str(), e.what());
    return 2;
  }
  std::printf("wrote %s: %dx%d, %s\n", args.out.c_str(), w, h, title.c_str());
  return 0;
}

}  // namespace

void AddPlotCommand(CLI::App* app, int* exit_code) {
  auto args = std::make_shared<PlotArgs>();
  CLI::App* cmd = app->add_subcommand(
      "plot", "draw a `run --events` replay: mode timeline and end-effector path, as a PNG");
  cmd->add_option("EVENTS", args->events, "events (JSON lines) from hydra-rt run --events")
      ->required();
  cmd->add_option("--out", args->out, "image to write (.png; any format OpenCV writes)")
      ->required();
  cmd->add_option("--width", args->width, "image width (px)")
      ->capture_default_str()
      ->check(CLI::Range(600, 8000));
  cmd->add_option("--height", args->height, "image height (px)")
      ->capture_default_str()
      ->check(CLI::Range(450, 8000));
  cmd->footer("Exit codes: 0 success, 2 bad input or usage (a malformed events file).");
  cmd->callback([args, exit_code] { *exit_code = Plot(*args); });
}

}  // namespace hydra::tools
