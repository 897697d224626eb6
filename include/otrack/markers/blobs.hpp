#pragma once
// Connected components of classified pixels, with moments, from raster passes over runs.
//
// A region of the frame is read row by row as runs of classified pixels; runs that touch
// (8-connected) are joined with a union-find, and each run adds its moments (exact for
// its pixels) to its component. The buffers are kept between frames: after the first frames there is no
// heap allocation unless a frame has more runs than any before it.
//
// Fused with a thresholder, and with `decimation` k > 1, the frame is first classified
// on a grid of every k-th pixel of every k-th row (1/k^2 of the pixels); only around the
// components found there is the frame classified pixel by pixel. Spheres cover many
// pixels at the working range, so this reads a small share of the frame and gives the
// same blobs as the full pass for every blob at least k pixels across (tested). With
// `max_rows`, a blob the coarse pass finds at least 2 x max_rows tall (and one patch there)
// is then read on every s-th row and pixel only, each run's ends pixel by pixel: its cost
// stops growing with its size, for a centroid about a tenth of a pixel off at most (tested),
// and a bounding box from the rows read.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include <otrack/core/concepts.hpp>
#include <otrack/core/observations.hpp>
#include <otrack/core/parameters.hpp>

namespace otrack {

struct BlobLimits {
  double min_area = 4.0;          // pixels
  double max_area = 1e12;         // pixels
  double min_roundness = 0.0;     // minor / major axis of the moment ellipse (1: a disc)
  double min_fill = 0.0;          // area / area of the moment ellipse (1: a filled ellipse)
  double max_kurtosis = 1e9;      // Blob::kurtosis (4/3: an ellipse; 1.4: a square)
  int decimation = 1;             // fused form: coarse grid step (1: classify every pixel)
  // Fused form with decimation > 1: a blob the coarse pass finds h >= 2 max_rows rows tall,
  // one patch on the grid and in a region of its own, is measured on every s-th row and
  // pixel of the frame, s = h / max_rows rounded down (so on max_rows to 2 max_rows - 1 of
  // its rows), so that its cost stops growing with its size; 0: every row.
  int max_rows = 0;
};

class Blobs {

 public:
  // A rectangle of the frame, half-open: [x0, x1) x [y0, y1); its blobs are measured on the
  // rows y with y % row_step == 0 (BlobLimits::max_rows).
  struct Region {
    int x0, y0, x1, y1;
    int row_step = 1;
  };

  Blobs() = default;
  explicit Blobs(BlobLimits limits) : limits_(limits) {
    if (limits_.decimation < 1) limits_.decimation = 1;
    check_rows();
  }

  [[nodiscard]] const BlobLimits& limits() const { return limits_; }
  BlobLimits& limits() { return limits_; }

  // Parameters by name (core/parameters.hpp): blobs.min_area, ...
  static constexpr std::string_view stage_name = "blobs";
  static constexpr auto parameters() {
    using B = Blobs;
    return std::tuple{
        param<B>("min_area", [](B& b) -> double& { return b.limits_.min_area; }, {0.0, 1e12}, "smallest blob (pixels)"),
        param<B>("max_area", [](B& b) -> double& { return b.limits_.max_area; }, {0.0, 1e12}, "largest blob (pixels)"),
        param<B>("min_roundness", [](B& b) -> double& { return b.limits_.min_roundness; }, {0.0, 1.0},
                 "minor / major axis of the moment ellipse, at least (1: a disc)"),
        param<B>("min_fill", [](B& b) -> double& { return b.limits_.min_fill; }, {0.0, 1.0},
                 "area / area of the moment ellipse, at least (1: a filled ellipse)"),
        param<B>("max_kurtosis", [](B& b) -> double& { return b.limits_.max_kurtosis; }, {0.0, 1e9},
                 "kurtosis of the blob, at most (4/3: an ellipse; 1.4: a square)"),
        param<B>("decimation", [](B& b) -> int& { return b.limits_.decimation; }, {1, 64},
                 "fused with its thresholder: coarse grid step (1: classify every pixel)"),
        param<B>("max_rows", [](B& b) -> int& { return b.limits_.max_rows; }, {0, 100000},
                 "with decimation: a blob 2x as tall is read on every s-th row and pixel (0: every row)")};
  }
  void parameters_changed() const {
    if (limits_.min_area > limits_.max_area) throw std::invalid_argument("min_area is above max_area");
    check_rows();
  }

  // From a written mask (non-zero = classified).
  BlobObservations process(const MaskFrame& mask) {
    const auto& img = mask.image;
    BlobObservations out;
    out.stamp = mask.stamp;
    scan(0, 0, img.width(), img.height(), [&](int y, int x0, int x1, auto&& emit) {
      const std::uint8_t* row = img.row(y);
      find_runs(x0, x1, [row](int x) { return row[x] != 0; }, emit);
    });
    emit_blobs(out);
    return out;
  }

  // Fused with a thresholder: pixels are classified as the runs are scanned; the mask
  // is never written.
  template <PixelFormat F, PixelClassifier<F> Threshold>
  BlobObservations process_fused(const Frame<F>& frame, const Threshold& threshold) {
    const auto& img = frame.image;
    BlobObservations out;
    out.stamp = frame.stamp;
    const auto classify = classified_runs(img, threshold);
    const int k = limits_.decimation;
    if (k == 1) {
      scan(0, 0, img.width(), img.height(), classify);
      emit_blobs(out);
      return out;
    }
    find_regions(img, threshold, k);
    scan_regions(img, threshold, out);
    return out;
  }

  // Fused, reading only the given regions (search windows: markers/sphere_windows.hpp), as
  // the whole-frame pass reads the frame (the coarse grid first, with `decimation`): the
  // same blobs as that pass for every blob wholly inside a region. Regions are clipped to
  // the frame and merged where they overlap.
  template <PixelFormat F, PixelClassifier<F> Threshold>
  BlobObservations process_fused_in(const Frame<F>& frame, const Threshold& threshold, const std::vector<Region>& regions) {
    const auto& img = frame.image;
    BlobObservations out;
    out.stamp = frame.stamp;
    windows_.clear();
    regions_.clear();
    for (Region r : regions) {
      r = {std::max(0, r.x0), std::max(0, r.y0), std::min(img.width(), r.x1), std::min(img.height(), r.y1)};
      if (r.x0 < r.x1 && r.y0 < r.y1) add_region(r);
    }
    if (const int k = limits_.decimation; k > 1) {
      windows_.swap(regions_);  // the merged windows; the coarse pass fills regions_ anew
      regions_.clear();
      for (const Region& w : windows_) find_regions_in(img, threshold, k, w);
    }
    sort_regions();
    scan_regions(img, threshold, out);
    return out;
  }

 private:
  // Only this at construction: limits made for a camera too small for the tool (min_area
  // above max_area) are taken, and find nothing.
  void check_rows() const {
    if (limits_.max_rows < 0 || (limits_.max_rows > 0 && limits_.max_rows < kMinRows))
      throw std::invalid_argument("max_rows is " + std::to_string(limits_.max_rows) + ": 0 (every row) or at least " +
                                  std::to_string(kMinRows) + " (fewer rows do not give a blob's shape)");
  }

  // The runs of row y in [x0, x1) as the thresholder classifies its pixels, for scan().
  template <PixelFormat F, class Threshold>
  static auto classified_runs(const ImageView<F>& img, const Threshold& threshold) {
    return [&img, &threshold](int y, int x0, int x1, auto&& emit) {
      // A region's rows are short and a frame's stride apart, too short for the hardware
      // prefetcher to follow; asking for a row a few ahead hides the memory latency that
      // otherwise dominates the region scan.
      if (y + kPrefetchRows < img.height()) prefetch_row(img.row(y + kPrefetchRows), x0 * F::kChannels, x1 * F::kChannels);
      const std::uint8_t* row = img.row(y);
      find_runs(x0, x1, [row, &threshold](int x) { return threshold.classify(row + x * F::kChannels); }, emit);
    };
  }

  // The runs of row y in [x0, x1), classified on every step-th pixel of the frame only, then
  // each run's two ends found pixel by pixel between its outermost samples and the next: the
  // ends (all a run's moments depend on) as exact as from every pixel, at a step-th of the
  // cost. A gap narrower than the step inside a run is not seen.
  template <PixelFormat F, class Threshold>
  static auto sampled_runs(const ImageView<F>& img, const Threshold& threshold, int step) {
    return [&img, &threshold, step](int y, int x0, int x1, auto&& emit) {
      if (const int ahead = y + kPrefetchRows * step; ahead < img.height())
        prefetch_row(img.row(ahead), x0 * F::kChannels, x1 * F::kChannels);
      const std::uint8_t* row = img.row(y);
      const auto in = [row, &threshold](int x) { return threshold.classify(row + x * F::kChannels); };
      const int g0 = (x0 + step - 1) / step, g1 = (x1 + step - 1) / step;  // samples g * step in [x0, x1)
      find_runs(g0, g1, [&in, step](int g) { return in(g * step); }, [&](int first, int last) {
        int a = first * step, b = last * step;
        while (a - 1 >= x0 && a - 1 > (first - 1) * step && in(a - 1)) --a;
        while (b + 1 < x1 && b + 1 < (last + 1) * step && in(b + 1)) ++b;
        emit(a, b);
      });
    };
  }

  struct Run {
    int x0, x1, y;  // x1 inclusive
    int parent;
  };
  // Raw moments sum(x^p y^q) up to order 2, and those of order 3 and 4 for the kurtosis.
  struct Moments {
    double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    double s30 = 0, s21 = 0, s12 = 0, s03 = 0, s40 = 0, s31 = 0, s22 = 0, s13 = 0, s04 = 0;
    int x_min = 0, y_min = 0, x_max = 0, y_max = 0;
  };
  static constexpr int kPrefetchRows = 3;
  static void prefetch_row(const std::uint8_t* row, int begin, int end) {
    for (int b = begin; b < end; b += 64) __builtin_prefetch(row + b);
    __builtin_prefetch(row + end - 1);
  }

  int find(int i) {
    while (runs_[static_cast<std::size_t>(i)].parent != i) {
      auto& r = runs_[static_cast<std::size_t>(i)];
      r.parent = runs_[static_cast<std::size_t>(r.parent)].parent;  // path halving
      i = r.parent;
    }
    return i;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    runs_[static_cast<std::size_t>(a)].parent = b;  // the older run stays the root
  }

  // Calls emit(first, last) for every run of pixels in [x0, x1) that `in` accepts, each
  // pixel classified once, as it is reached.
  template <class In, class Emit>
  static void find_runs(int x0, int x1, In&& in, Emit&& emit) {
    for (int x = x0; x < x1;) {
      while (x < x1 && !in(x)) ++x;
      if (x == x1) return;
      const int first = x;
      while (x < x1 && in(x)) ++x;
      emit(first, x - 1);
    }
  }

  // Components of the classified pixels in [x0, x1) x [y0, y1): fills runs_ and moments_
  // (frame coordinates; a component's moments sit at its root run). `row_runs(y, x0, x1,
  // emit)` reports the runs of row y.
  // With step > 1, only the rows y % step == 0 are read (rows of the frame, so that any
  // region holding a blob reads the same rows of it), each standing for `step` rows in the
  // moments; runs of consecutive rows read join as neighbouring rows do.
  template <class RowRuns>
  void scan(int x0, int y0, int x1, int y1, RowRuns&& row_runs, int step = 1) {
    runs_.clear();
    std::size_t prev_begin = 0, prev_end = 0;
    for (int y = y0 + (step - y0 % step) % step; y < y1; y += step) {
      const std::size_t cur_begin = runs_.size();
      row_runs(y, x0, x1, [&](int first, int last) {
        const int id = static_cast<int>(runs_.size());
        runs_.push_back({first, last, y, id});
      });
      // Join with the runs of the row above that touch (8-connectivity).
      std::size_t p = prev_begin;
      for (std::size_t c = cur_begin; c < runs_.size(); ++c) {
        const Run cur = runs_[c];
        while (p < prev_end && runs_[p].x1 + 1 < cur.x0) ++p;
        for (std::size_t q = p; q < prev_end && runs_[q].x0 <= cur.x1 + 1; ++q)
          unite(static_cast<int>(c), static_cast<int>(q));
      }
      prev_begin = cur_begin;
      prev_end = runs_.size();
    }
    // Moments per component (pixel centres at integer coordinates).
    moments_.assign(runs_.size(), Moments{});
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      const Run& r = runs_[i];
      Moments& m = moments_[static_cast<std::size_t>(find(static_cast<int>(i)))];
      const double w = step, n = w * (r.x1 - r.x0 + 1), y = r.y;
      const double sx = n * (r.x0 + r.x1) / 2.0;
      const double sxx = w * (sum_sq(r.x1) - sum_sq(r.x0 - 1));
      if (m.n == 0) { m.x_min = r.x0; m.x_max = r.x1; m.y_min = r.y; m.y_max = r.y; }
      m.n += n; m.sx += sx; m.sy += n * y; m.sxx += sxx; m.syy += n * y * y; m.sxy += y * sx;
      const double s3 = w * (sum_cube(r.x1) - sum_cube(r.x0 - 1)), s4 = w * (sum_fourth(r.x1) - sum_fourth(r.x0 - 1));
      const double yy = y * y;
      m.s30 += s3; m.s21 += y * sxx; m.s12 += yy * sx; m.s03 += n * yy * y;
      m.s40 += s4; m.s31 += y * s3; m.s22 += yy * sxx; m.s13 += yy * y * sx; m.s04 += n * yy * yy;
      m.x_min = std::min(m.x_min, r.x0); m.x_max = std::max(m.x_max, r.x1);
      m.y_max = std::max(m.y_max, r.y);
    }
  }

  // The components of the last scan as blobs, within the limits.
  void emit_blobs(BlobObservations& out) {
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      if (runs_[i].parent != static_cast<int>(i)) continue;
      const Moments& m = moments_[i];
      if (m.n < limits_.min_area || m.n > limits_.max_area) continue;
      Blob b;
      b.area = m.n;
      b.centroid = {m.sx / m.n, m.sy / m.n};
      b.radius = std::sqrt(m.n / std::numbers::pi);
      const auto [l_major, l_minor] = axes_of(m);
      b.roundness = l_major > 0 ? std::sqrt(l_minor / l_major) : 1.0;
      b.fill = fill_of(m);  // a uniform ellipse, semi-axes a, b: variances a^2/4, b^2/4
      b.x_min = m.x_min; b.y_min = m.y_min; b.x_max = m.x_max; b.y_max = m.y_max;
      b.kurtosis = kurtosis_of(m);
      if (b.roundness < limits_.min_roundness || b.fill < limits_.min_fill) continue;
      if (b.kurtosis > limits_.max_kurtosis) continue;
      if (!out.blobs.push_back(b)) ++out.dropped;
    }
  }

  // Coarse pass: classify every k-th pixel of every k-th row, find components on that
  // grid, and turn each into a region of the frame with a margin of k + 1 (a convex
  // blob at least k across reaches less than k beyond its outermost sample). Overlapping
  // regions are merged, so no blob is found twice.
  template <PixelFormat F, class Threshold>
  void find_regions(const ImageView<F>& img, const Threshold& threshold, int k) {
    regions_.clear();
    find_regions_in(img, threshold, k, {0, 0, img.width(), img.height()});
    sort_regions();
  }

  // The coarse pass over one area of the frame (the whole frame, or a search window): adds
  // its regions to regions_.
  // The grid is the frame's (every k-th pixel from 0), so that a window sees a blob's grid
  // cells as the whole-frame pass does, and makes the same region of it.
  template <PixelFormat F, class Threshold>
  void find_regions_in(const ImageView<F>& img, const Threshold& threshold, int k, Region area) {
    const int ox = area.x0 / k * k, oy = area.y0 / k * k;
    scan_grid(img, threshold, k, area);
    const int margin = k + 1;
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      if (runs_[i].parent != static_cast<int>(i)) continue;
      const Moments& m = moments_[i];
      // Too small to hold a blob of min_area, or too big to fit max_area, even allowing
      // a grid step all round: skip it before reading its pixels (large colour patches).
      const double cells = m.n, rim = 4.0 * std::sqrt(cells) + 4.0;
      if ((cells + rim) * k * k < limits_.min_area) continue;
      if ((cells - rim) * k * k > limits_.max_area) continue;
      // The shape tests below judge one patch. Blobs that the grid joins (two alike spheres a
      // pixel apart: kurtosis 1.37-1.39, roundness 0.4) do not fill their moment ellipse
      // (0.87-0.91 on the grid, where a bar or a square fills 0.95 of it): those are read on
      // every row and pixel. (A sphere joined to a blob a third its size or less fills 0.93-
      // 0.95 of it, and is still dropped with it.)
      const bool one_patch = fill_of(m) >= kGridOnePatchFill;
      // Clearly elongated already on the grid (a bar of marker colour): a round marker
      // cannot be in it. Only where the grid sees enough cells to tell, and with slack.
      if (one_patch && cells >= 12.0 && limits_.min_roundness > 0.0 && roundness_of(m) < 0.6 * limits_.min_roundness)
        continue;
      // Clearly no ellipse already on the grid (a square patch of marker colour): sampled
      // ellipses 6+ cells across stay within 4/3 + 0.02, squares reach 1.4 (docs/results.md).
      if (one_patch && cells >= kKurtosisCells && kurtosis_of(m) > limits_.max_kurtosis + kGridKurtosisSlack) continue;
      const int height = (m.y_max - m.y_min + 1) * k;
      const int row_step = limits_.max_rows > 0 && one_patch ? std::max(1, height / limits_.max_rows) : 1;
      add_region({std::max(0, ox + m.x_min * k - margin), std::max(0, oy + m.y_min * k - margin),
                  std::min(img.width(), ox + m.x_max * k + margin + 1), std::min(img.height(), oy + m.y_max * k + margin + 1),
                  row_step});
    }
  }

  // Classifies the pixels of `area` on the grid of every k-th pixel of every k-th row of the
  // frame, and finds the grid's components (runs_ and moments_ in grid cells, from the
  // first grid point of the area).
  template <PixelFormat F, class Threshold>
  void scan_grid(const ImageView<F>& img, const Threshold& threshold, int k, Region area) {
    const int ox = area.x0 / k * k, oy = area.y0 / k * k;
    const int gw = (area.x1 - ox + k - 1) / k, gh = (area.y1 - oy + k - 1) / k;
    scan(0, 0, gw, gh, [&](int gy, int x0, int x1, auto&& emit) {
      const int y = oy + gy * k;
      if (const int ahead = y + kPrefetchRows * k; ahead < area.y1)
        prefetch_row(img.row(ahead), ox * F::kChannels, area.x1 * F::kChannels);
      const std::uint8_t* row = img.row(y) + ox * F::kChannels;
      find_runs(x0, x1, [row, k, &threshold](int g) { return threshold.classify(row + g * k * F::kChannels); }, emit);
    });
  }

  // Adds a region to regions_, merged with every region it overlaps, repeatedly, until it
  // overlaps none: no blob is found twice.
  void add_region(Region r) {
    for (bool merged = true; merged;) {
      merged = false;
      for (std::size_t j = 0; j < regions_.size(); ++j) {
        const Region& o = regions_[j];
        if (o.x0 < r.x1 && r.x0 < o.x1 && o.y0 < r.y1 && r.y0 < o.y1) {
          // Blobs close enough to share a region may be a few pixels apart: every row and pixel,
          // so that sampling cannot miss the gap between them.
          r = {std::min(r.x0, o.x0), std::min(r.y0, o.y0), std::max(r.x1, o.x1), std::max(r.y1, o.y1), 1};
          regions_[j] = regions_.back();
          regions_.pop_back();
          merged = true;
          break;
        }
      }
    }
    regions_.push_back(r);
  }
  // Raster order, so that blobs come out in the same order as from a full pass.
  void sort_regions() {
    std::sort(regions_.begin(), regions_.end(),
              [](const Region& a, const Region& b) { return a.y0 != b.y0 ? a.y0 < b.y0 : a.x0 < b.x0; });
  }
  template <PixelFormat F, class Threshold>
  void scan_regions(const ImageView<F>& img, const Threshold& threshold, BlobObservations& out) {
    const auto row_runs = classified_runs(img, threshold);
    for (std::size_t i = 0; i < regions_.size(); ++i) {
      const Region r = regions_[i];
      if (r.row_step > 1)  // a tall blob: every row_step-th row, and on it every row_step-th pixel
        scan(r.x0, r.y0, r.x1, r.y1, sampled_runs(img, threshold, r.row_step), r.row_step);
      else
        scan(r.x0, r.y0, r.x1, r.y1, row_runs);
      emit_blobs(out);
    }
  }

  // Variances along the major and minor axes of a component's moment ellipse.
  static std::pair<double, double> axes_of(const Moments& m) {
    const double cx = m.sx / m.n, cy = m.sy / m.n;
    const double cxx = m.sxx / m.n - cx * cx, cyy = m.syy / m.n - cy * cy, cxy = m.sxy / m.n - cx * cy;
    const double half_tr = (cxx + cyy) / 2.0;
    const double d = std::sqrt(std::max(0.0, half_tr * half_tr - (cxx * cyy - cxy * cxy)));
    return {half_tr + d, std::max(0.0, half_tr - d)};
  }
  // Area over the area of the moment ellipse (1: a filled ellipse; Blob::fill).
  static double fill_of(const Moments& m) {
    const auto [major, minor] = axes_of(m);
    const double ellipse_area = 4.0 * std::numbers::pi * std::sqrt(major * minor);
    return ellipse_area > 0 ? m.n / ellipse_area : 1.0;
  }
  static double roundness_of(const Moments& m) {
    const auto [major, minor] = axes_of(m);
    return major > 0 ? std::sqrt(minor / major) : 1.0;
  }

  // E[m^2] / E[m]^2, m = d' C^-1 d the squared Mahalanobis distance of a pixel from the
  // centroid (C the covariance): from the central moments of order 2 and 4.
  static double kurtosis_of(const Moments& m) {
    if (m.n < 3) return 0.0;
    const double n = m.n, cx = m.sx / n, cy = m.sy / n;
    const double mu20 = m.sxx / n - cx * cx, mu02 = m.syy / n - cy * cy, mu11 = m.sxy / n - cx * cy;
    const double det = mu20 * mu02 - mu11 * mu11;
    if (det <= 0.0) return 0.0;
    // Raw to central moments of order 4 (E[(x - cx)^p (y - cy)^q], p + q = 4).
    const double e20 = m.sxx / n, e11 = m.sxy / n, e02 = m.syy / n;
    const double e30 = m.s30 / n, e21 = m.s21 / n, e12 = m.s12 / n, e03 = m.s03 / n;
    const double e40 = m.s40 / n, e31 = m.s31 / n, e22 = m.s22 / n, e13 = m.s13 / n, e04 = m.s04 / n;
    const double c40 = e40 - 4 * cx * e30 + 6 * cx * cx * e20 - 3 * cx * cx * cx * cx;
    const double c04 = e04 - 4 * cy * e03 + 6 * cy * cy * e02 - 3 * cy * cy * cy * cy;
    const double c31 = e31 - 3 * cx * e21 - cy * e30 + 3 * cx * cx * e11 + 3 * cx * cy * e20 - 3 * cx * cx * cx * cy;
    const double c13 = e13 - 3 * cy * e12 - cx * e03 + 3 * cy * cy * e11 + 3 * cx * cy * e02 - 3 * cy * cy * cy * cx;
    const double c22 = e22 - 2 * cx * e12 - 2 * cy * e21 + cx * cx * e02 + cy * cy * e20 + 4 * cx * cy * e11 -
                       3 * cx * cx * cy * cy;
    // C^-1 = [a b; b c]; m = a dx^2 + 2b dx dy + c dy^2, E[m] = 2.
    const double a = mu02 / det, b = -mu11 / det, c = mu20 / det;
    const double em2 = a * a * c40 + 4 * a * b * c31 + (4 * b * b + 2 * a * c) * c22 + 4 * b * c * c13 + c * c * c04;
    return em2 / 4.0;
  }

  static double sum_sq(int k) {  // 0^2 + 1^2 + ... + k^2 (0 for k < 0)
    if (k < 0) return 0.0;
    const double kk = k;
    return kk * (kk + 1) * (2 * kk + 1) / 6.0;
  }
  static double sum_cube(int k) {  // 0^3 + ... + k^3
    if (k < 0) return 0.0;
    const double t = 0.5 * k * (k + 1.0);
    return t * t;
  }
  static double sum_fourth(int k) {  // 0^4 + ... + k^4
    if (k < 0) return 0.0;
    const double kk = k;
    return kk * (kk + 1) * (2 * kk + 1) * (3 * kk * kk + 3 * kk - 1) / 30.0;
  }

  static constexpr double kKurtosisCells = 30.0;
  static constexpr double kGridOnePatchFill = 0.93;
  static constexpr int kMinRows = 8;
  static constexpr double kGridKurtosisSlack = 0.015;

  BlobLimits limits_{};
  std::vector<Run> runs_;
  std::vector<Moments> moments_;
  std::vector<Region> regions_;
  std::vector<Region> windows_;  // process_fused_in's merged windows
};
static_assert(MarkerExtractor<Blobs, MaskFrame>);
static_assert(!std::is_polymorphic_v<Blobs>);

}  // namespace otrack
