#pragma once
// The definitions behind otrack/synth/synthetic_source.hpp (the renderer): inline in the
// header-only library, compiled once into otrack::compiled otherwise (core/config.hpp).

#include <otrack/synth/synthetic_source.hpp>

namespace otrack {

OTRACK_INLINE SyntheticSource::SyntheticSource(SceneConfig config, int camera)
    : config_(std::move(config)), camera_index_(camera) {
  config_.validate();
  if (camera < 0 || static_cast<std::size_t>(camera) >= config_.rig.size())
    throw std::invalid_argument("otrack::SyntheticSource: camera " + std::to_string(camera) +
                                " is not in the rig of " + std::to_string(config_.rig.size()));
  camera_ = config_.rig[static_cast<std::size_t>(camera)];
  width_ = camera_.width();
  height_ = camera_.height();
  layout_ = detail::scene_layout(config_);
  limits_ = detail::view_limits(camera_);
  rays_ = detail::RayMap(camera_);

  const detail::SphereLook fallback = detail::sphere_look(HsvRange{{20, 100, 100}, {35, 255, 255}}, -1.0);
  const detail::SphereLook* first_look = nullptr;
  for (const Tool& t : config_.tools) {
    std::vector<detail::SphereLook> looks;  // one per sphere
    if (t.kind == MarkerKind::spheres)
      for (std::size_t i = 0; i < t.spheres.points.size(); ++i)
        looks.push_back(detail::sphere_look(t.spheres.colors.empty() ? t.spheres.color : t.spheres.colors[i],
                                            config_.lighting.ambient));
    looks_.push_back(looks.empty() ? std::vector<detail::SphereLook>{fallback} : std::move(looks));
    std::vector<detail::ArucoTexture> tex;
    for (const ArucoMarker& m : t.aruco)
      tex.push_back(detail::make_aruco_texture(m, config_.aruco_quiet_zone));
    textures_.push_back(std::move(tex));
  }
  for (std::size_t k = 0; k < config_.tools.size(); ++k)
    if (config_.tools[k].kind == MarkerKind::spheres && first_look == nullptr) first_look = &looks_[k].front();
  if (first_look == nullptr) first_look = &fallback;

  make_background(*first_look);
  if (config_.noise_sigma > 0.0)
    noise_ = detail::noise_field(
        frame_bytes(), config_.noise_sigma,
        detail::mix_seed(config_.seed, 0x6e6f697365ull + static_cast<std::uint64_t>(camera)));
  frame_.create(height_, width_, CV_8UC3);
  geometry_.resize(detail::kMaxBlurSamples + 1);  // the sub-frame instants, and the truth's
  coarse_rows_.resize(
      static_cast<std::size_t>(2 * detail::kMaxBlurSamples * (width_ / detail::kBlock + 2)));
  bounds_.resize(detail::kMaxBlurSamples);
}

OTRACK_INLINE Frame<Bgr8> SyntheticSource::render(std::uint64_t frame) {
  const double t = config_.timestamp(frame);
  const int samples = config_.motion_blur.enabled ? config_.motion_blur.samples : 1;
  const double exposure = config_.motion_blur.exposure / config_.fps;
  for (int s = 0; s < samples; ++s) {
    const double ts = samples == 1 ? t : t + exposure * ((s + 0.5) / samples - 0.5);
    detail::scene_geometry(config_, layout_, camera_index_, ts, frame,
                           geometry_[static_cast<std::size_t>(s)]);
  }
  // The truth is the mid-exposure instant.
  detail::SceneGeometry& g_truth = geometry_[samples == 1 ? 0 : detail::kMaxBlurSamples];
  if (samples != 1) detail::scene_geometry(config_, layout_, camera_index_, t, frame, g_truth);
  truth_ = detail::frame_truth(config_, g_truth, camera_, limits_, frame, camera_index_);

  const double gain = config_.brightness.gain(frame, config_.frame_count);
  const std::size_t noise_offset = noise_.empty()
                                       ? 0
                                       : detail::mix_seed(detail::mix_seed(config_.seed, frame),
                                                          static_cast<std::uint64_t>(camera_index_) + 1) %
                                             detail::kNoisePad;
  base_pass(gain, noise_offset);

  compute_bounds(samples);
  const detail::SceneGeometry& g0 = geometry_[0];
  const std::size_t n_spheres = g0.spheres.size(), n_objects = n_spheres + g0.planes.size();
  rects_.clear();
  for (std::size_t j = 0; j < n_objects; ++j) {
    detail::PixelRect r;
    for (int s = 0; s < samples; ++s) r.unite(object_rect(geometry_[static_cast<std::size_t>(s)], j));
    rects_.push_back(r);
  }
  for (std::size_t j = 0; j < n_objects; ++j) {
    if (rects_[j].empty()) continue;
    // Everything whose area meets this one can show in it, nearest first decides.
    StaticVector<int, detail::kMaxSceneObjects> candidates;
    for (std::size_t i = 0; i < n_objects; ++i)
      if (rects_[i].overlaps(rects_[j])) candidates.push_back(static_cast<int>(i));
    render_rect(rects_[j], candidates.span(), samples, gain, noise_offset);
  }

  Frame<Bgr8> out{ImageView<Bgr8>::from(frame_), {}};
  out.stamp.timestamp = t;
  out.stamp.sequence = frame;
  out.stamp.camera_id = camera_index_;
  out.stamp.arrival = std::chrono::steady_clock::now();
  return out;
}

OTRACK_INLINE void SyntheticSource::make_background(const detail::SphereLook& colour_look) {
  const std::uint64_t seed =
      detail::mix_seed(config_.seed, 0xb9ull + static_cast<std::uint64_t>(camera_index_));
  background_ = config_.background.image_path.empty()
                    ? detail::textured_background(width_, height_, seed)
                    : detail::load_background(config_.background.image_path, width_, height_);
  if (config_.background.image_path.empty()) detail::remove_marker_colours(background_, config_.tools);
  const Distractors& d = config_.distractors;
  if (d.color_bars + d.color_squares + d.black_squares <= 0) return;
  constexpr int kScale = detail::kKeepOutScale;
  cv::Mat keep_out((height_ + kScale - 1) / kScale, (width_ + kScale - 1) / kScale, CV_8U, cv::Scalar(0));
  if (d.avoid_tool_path) mark_tool_path(keep_out);
  const Eigen::Vector3d c = colour_look.bgr_top * 0.85;
  detail::draw_distractors(background_, d, keep_out, cv::Scalar(c.x(), c.y(), c.z()),
                           detail::mix_seed(seed, 0xd15ull));
}

OTRACK_INLINE void SyntheticSource::mark_tool_path(cv::Mat& keep_out) const {
  const std::uint64_t n = config_.frame_count;
  const std::uint64_t step = std::max<std::uint64_t>(1, n / 600);
  detail::SceneGeometry g;
  const double scale = 1.0 / detail::kKeepOutScale;
  const auto mark = [&](const Eigen::Vector3d& c, double radius) {
    if (c.z() <= radius) return;
    const Eigen::Vector2d n2(c.x() / c.z(), c.y() / c.z());
    if (n2.squaredNorm() > limits_.r2_max) return;
    const Eigen::Vector2d px = camera_.project(c);
    const double r = camera_.fx() * radius / c.z() + 16.0;
    cv::circle(keep_out, cv::Point(cvRound(px.x() * scale), cvRound(px.y() * scale)),
               cvRound(r * scale) + 1, cv::Scalar(255), cv::FILLED);
  };
  for (std::uint64_t f = 0; f < n; f += step) {
    detail::scene_geometry(config_, layout_, camera_index_, config_.timestamp(f), f, g);
    for (const auto& s : g.spheres) mark(s.centre, s.radius);
    for (const auto& p : g.planes)
      if (p.kind == detail::PlaneKind::aruco) mark(p.origin, p.half_x * std::sqrt(2.0));
  }
}

OTRACK_INLINE void SyntheticSource::base_pass(double gain, std::size_t noise_offset) {
  const std::size_t n = frame_bytes();
  const std::uint8_t* src = background_.data;
  std::uint8_t* dst = frame_.data;
  const int g = static_cast<int>(std::lround(gain * 256.0));
  if (noise_.empty()) {
    if (g == 256) {
      std::memcpy(dst, src, n);
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const int v = (src[i] * g + 128) >> 8;
      dst[i] = static_cast<std::uint8_t>(v > 255 ? 255 : v);
    }
    return;
  }
  const std::int8_t* nz = noise_.data() + noise_offset;
  if (g == 256) {
    for (std::size_t i = 0; i < n; ++i) {
      const int v = src[i] + nz[i];
      dst[i] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const int v = ((src[i] * g + 128) >> 8) + nz[i];
      dst[i] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
  }
}

OTRACK_INLINE detail::PixelRect SyntheticSource::object_rect(const detail::SceneGeometry& g, std::size_t j) const {
  double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
  bool ok = true;
  const auto add = [&](const Eigen::Vector3d& p) {
    if (p.z() <= 1e-6) {
      ok = false;
      return;
    }
    const double x = p.x() / p.z(), y = p.y() / p.z();
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  };
  if (j < g.spheres.size()) {
    const detail::SphereItem& s = g.spheres[j];
    const double dist = s.centre.norm();
    if (dist <= s.radius * 1.01) return {};
    const Eigen::Vector3d axis = s.centre / dist, e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
    const double r2 = s.radius * s.radius;
    const Eigen::Vector3d lc = s.centre * (1.0 - r2 / (dist * dist));
    const double rho = s.radius * std::sqrt(dist * dist - r2) / dist;
    constexpr int kRim = 32;
    for (int i = 0; i < kRim; ++i) {
      const double a = 2.0 * std::numbers::pi * i / kRim;
      add(lc + rho * (std::cos(a) * e1 + std::sin(a) * e2));
    }
  } else {
    const detail::PlaneItem& p = g.planes[j - g.spheres.size()];
    for (const double su : {-1.0, 1.0})
      for (const double sv : {-1.0, 1.0}) add(p.origin + su * p.half_x * p.ex + sv * p.half_y * p.ey);
  }
  if (!ok) return {};
  x0 = std::max(x0, rays_.x_min());
  x1 = std::min(x1, rays_.x_max());
  y0 = std::max(y0, rays_.y_min());
  y1 = std::min(y1, rays_.y_max());
  if (x0 >= x1 || y0 >= y1) return {};
  double px0 = 1e30, py0 = 1e30, px1 = -1e30, py1 = -1e30;
  constexpr int kEdge = 8;
  for (int i = 0; i <= kEdge; ++i) {
    const double a = static_cast<double>(i) / kEdge;
    const double xa = x0 + a * (x1 - x0), ya = y0 + a * (y1 - y0);
    for (const Eigen::Vector2d& n : {Eigen::Vector2d(xa, y0), Eigen::Vector2d(xa, y1),
                                     Eigen::Vector2d(x0, ya), Eigen::Vector2d(x1, ya)}) {
      const Eigen::Vector2d px = camera_.to_pixel(camera_.distort(n));
      px0 = std::min(px0, px.x());
      px1 = std::max(px1, px.x());
      py0 = std::min(py0, px.y());
      py1 = std::max(py1, px.y());
    }
  }
  detail::PixelRect r;
  r.x0 = std::clamp(static_cast<int>(std::floor(px0)) - 2, 0, width_);
  r.y0 = std::clamp(static_cast<int>(std::floor(py0)) - 2, 0, height_);
  r.x1 = std::clamp(static_cast<int>(std::ceil(px1)) + 3, 0, width_);
  r.y1 = std::clamp(static_cast<int>(std::ceil(py1)) + 3, 0, height_);
  return r;
}

OTRACK_INLINE detail::Hit SyntheticSource::trace(const Eigen::Vector3d& d, const detail::SceneGeometry& g,
                                         std::span<const int> candidates) {
  detail::Hit best;
  const int n_spheres = static_cast<int>(g.spheres.size());
  for (const int j : candidates) {
    if (j < n_spheres) {
      const double s = detail::hit_sphere(d, g.spheres[static_cast<std::size_t>(j)]);
      if (s < best.s) {
        best.object = j;
        best.s = s;
      }
    } else {
      double u = 0.0, v = 0.0;
      const double s = detail::hit_plane(d, g.planes[static_cast<std::size_t>(j - n_spheres)], u, v);
      if (s < best.s) best = {j, s, u, v};
    }
  }
  return best;
}

OTRACK_INLINE int SyntheticSource::classify(const detail::Hit& h, const Eigen::Vector3d& d, const detail::SceneGeometry& g,
                             int& cell) const {
  cell = 0;
  if (h.object < 0) return 0;
  const int base = 2 * (h.object + 1);
  const int n_spheres = static_cast<int>(g.spheres.size());
  if (h.object < n_spheres) return base;
  const detail::PlaneItem& p = g.planes[static_cast<std::size_t>(h.object - n_spheres)];
  if (p.kind != detail::PlaneKind::aruco || p.normal.dot(d) >= 0.0) return base;
  const auto& tex = textures_[static_cast<std::size_t>(p.tool)][static_cast<std::size_t>(p.marker)];
  cell = detail::aruco_cell(tex, h.u, h.v);
  return base + (tex.white_at(h.u, h.v) ? 1 : 0);
}

OTRACK_INLINE Eigen::Vector3d SyntheticSource::shade(const detail::Hit& h, const Eigen::Vector3d& d,
                                      const detail::SceneGeometry& g, int cls) const {
  const bool ring_light = config_.lighting.to_light.isZero();
  const Eigen::Vector3d to_light =
      ring_light ? Eigen::Vector3d::Zero() : Eigen::Vector3d(config_.lighting.to_light.normalized());
  const int n_spheres = static_cast<int>(g.spheres.size());
  if (h.object < n_spheres) {
    const Eigen::Vector3d p = h.s * d;
    const Eigen::Vector3d sphere_light = ring_light ? Eigen::Vector3d(-p.normalized()) : to_light;
    const detail::SphereItem& s = g.spheres[static_cast<std::size_t>(h.object)];
    const detail::SphereLook& look = looks_[static_cast<std::size_t>(s.tool)][static_cast<std::size_t>(s.marker)];
    const double lambert = std::max(0.0, (p - s.centre).dot(sphere_light) / s.radius);
    return look.bgr_top * (look.ambient + (1.0 - look.ambient) * lambert);
  }
  const detail::PlaneItem& pl = g.planes[static_cast<std::size_t>(h.object - n_spheres)];
  // A flat card is lit nearly evenly: one Lambert factor for the whole plane (at its centre).
  const Eigen::Vector3d plane_light = ring_light ? Eigen::Vector3d(-pl.origin.normalized()) : to_light;
  const double light = 0.75 + 0.25 * std::abs(pl.normal.dot(plane_light));
  if (pl.kind == detail::PlaneKind::aruco) {
    if (pl.normal.dot(d) >= 0.0) return Eigen::Vector3d::Constant(170.0 * light);  // the back of the card
    const auto& tex = textures_[static_cast<std::size_t>(pl.tool)][static_cast<std::size_t>(pl.marker)];
    const double white = cls >= 0 ? (cls & 1) : tex.sample(h.u, h.v);
    return Eigen::Vector3d::Constant((20.0 + 215.0 * white) * light);
  }
  const auto& c = config_.occluders[static_cast<std::size_t>(pl.occluder)].bgr;
  return Eigen::Vector3d(c[0], c[1], c[2]) * light;
}

OTRACK_INLINE detail::CornerSample SyntheticSource::corner(int x, int y, const detail::SceneGeometry& g,
                                            std::span<const int> candidates) const {
  const Eigen::Vector3d d = rays_.corner_ray(x, y);
  const detail::Hit h = trace(d, g, candidates);
  detail::CornerSample c;
  c.cls = classify(h, d, g, c.cell);
  if (h.object >= 0) c.bgr = shade(h, d, g, c.cls).cast<float>();
  c.n = Eigen::Vector2f(static_cast<float>(d.x()), static_cast<float>(d.y()));
  return c;
}

OTRACK_INLINE void SyntheticSource::write_pixel(int x, int y, const Eigen::Vector3d& sum, int samples, double gain,
                   const std::int8_t* noise) {
  const Eigen::Vector3d colour = sum * (gain / samples);
  const std::size_t idx = (static_cast<std::size_t>(y) * width_ + x) * 3;
  std::uint8_t* o = frame_.ptr<std::uint8_t>(y) + 3 * x;
  for (int ch = 0; ch < 3; ++ch) {
    double v = colour[ch] + (noise ? noise[idx + static_cast<std::size_t>(ch)] : 0) + 0.5;
    v = v < 0.0 ? 0.0 : (v > 255.0 ? 255.0 : v);
    o[ch] = static_cast<std::uint8_t>(v);
  }
}

OTRACK_INLINE void SyntheticSource::render_rect(const detail::PixelRect& r, std::span<const int> candidates, int samples, double gain,
                   std::size_t noise_offset) {
  constexpr int kB = detail::kBlock;
  const int w = r.x1 - r.x0;
  const int blocks = (w + kB - 1) / kB;
  const std::size_t row_len = static_cast<std::size_t>(width_ / kB + 2);
  std::array<detail::CornerSample*, detail::kMaxBlurSamples> top{}, bottom{};
  for (int s = 0; s < samples; ++s) {
    top[static_cast<std::size_t>(s)] = coarse_rows_.data() + static_cast<std::size_t>(2 * s) * row_len;
    bottom[static_cast<std::size_t>(s)] =
        coarse_rows_.data() + static_cast<std::size_t>(2 * s + 1) * row_len;
  }
  const auto coarse_row = [&](detail::CornerSample* out, int y, int s) {
    for (int i = 0; i <= blocks; ++i)
      out[i] = corner(std::min(r.x0 + kB * i, r.x1), y, geometry_[static_cast<std::size_t>(s)], candidates);
  };
  for (int s = 0; s < samples; ++s) coarse_row(top[static_cast<std::size_t>(s)], r.y0, s);
  const std::int8_t* noise = noise_.empty() ? nullptr : noise_.data() + noise_offset;

  for (int by = r.y0; by < r.y1; by += kB) {
    const int bh = std::min(kB, r.y1 - by);
    for (int s = 0; s < samples; ++s) coarse_row(bottom[static_cast<std::size_t>(s)], by + bh, s);
    for (int bi = 0; bi < blocks; ++bi) {
      const int bx = r.x0 + kB * bi, bw = std::min(kB, r.x1 - bx);
      bool empty = true, interior = true;
      for (int s = 0; s < samples && (empty || interior); ++s) {
        const auto si = static_cast<std::size_t>(s);
        const detail::CornerSample* q[4] = {&top[si][bi], &top[si][bi + 1], &bottom[si][bi],
                                            &bottom[si][bi + 1]};
        const bool same = q[0]->cls == q[1]->cls && q[0]->cls == q[2]->cls && q[0]->cls == q[3]->cls &&
                          q[0]->cell == q[1]->cell && q[0]->cell == q[2]->cell && q[0]->cell == q[3]->cell;
        if (!same) {
          empty = interior = false;
          break;
        }
        // The block's bounding circle in normalised coordinates (with room for the lens
        // bending its sides).
        Eigen::Vector2d centre = Eigen::Vector2d::Zero();
        for (const auto* c : q) centre += c->n.cast<double>();
        centre *= 0.25;
        double rho = 0.0;
        for (const auto* c : q) rho = std::max(rho, (c->n.cast<double>() - centre).norm());
        rho = rho * 1.1 + 1e-7;
        const int own = q[0]->cls == 0 ? -1 : q[0]->cls / 2 - 1;
        if (own >= 0)
          empty = false;
        else
          interior = false;
        for (const int j : candidates)
          if (j != own && !bounds_[si][static_cast<std::size_t>(j)].misses(centre, rho)) {
            empty = interior = false;
            break;
          }
      }
      if (empty) continue;  // the base pass already wrote the background
      if (interior) {
        for (int y = by; y < by + bh; ++y)
          for (int x = bx; x < bx + bw; ++x) {
            const float fx = static_cast<float>(x - bx + 0.5) / static_cast<float>(bw);
            const float fy = static_cast<float>(y - by + 0.5) / static_cast<float>(bh);
            Eigen::Vector3d sum = Eigen::Vector3d::Zero();
            for (int s = 0; s < samples; ++s) {
              const auto si = static_cast<std::size_t>(s);
              const Eigen::Vector3f c = (1 - fy) * ((1 - fx) * top[si][bi].bgr + fx * top[si][bi + 1].bgr) +
                                        fy * ((1 - fx) * bottom[si][bi].bgr + fx * bottom[si][bi + 1].bgr);
              sum += c.cast<double>();
            }
            write_pixel(x, y, sum, samples, gain, noise);
          }
        continue;
      }
      render_block(bx, by, bw, bh, bi, top, bottom, candidates, samples, gain, noise);
    }
    std::swap(top, bottom);
  }
}

OTRACK_INLINE void SyntheticSource::render_block(int bx, int by, int bw, int bh, int bi,
                    const std::array<detail::CornerSample*, detail::kMaxBlurSamples>& top,
                    const std::array<detail::CornerSample*, detail::kMaxBlurSamples>& bottom,
                    std::span<const int> candidates, int samples, double gain, const std::int8_t* noise) {
  constexpr int kB = detail::kBlock;
  constexpr int kStride = kB + 1;
  std::array<detail::CornerSample, kStride * kStride * detail::kMaxBlurSamples> grid;
  for (int s = 0; s < samples; ++s) {
    const auto si = static_cast<std::size_t>(s);
    detail::CornerSample* gs = grid.data() + si * kStride * kStride;
    for (int jy = 0; jy <= bh; ++jy)
      for (int jx = 0; jx <= bw; ++jx) {
        detail::CornerSample& c = gs[jy * kStride + jx];
        if ((jx == 0 || jx == bw) && (jy == 0 || jy == bh)) {
          c = (jy == 0 ? top : bottom)[si][bi + (jx == 0 ? 0 : 1)];
        } else {
          c = corner(bx + jx, by + jy, geometry_[si], candidates);
        }
      }
  }
  constexpr int kSub = detail::kSupersample;
  constexpr double kSubWeight = 1.0 / (kSub * kSub);
  for (int jy = 0; jy < bh; ++jy) {
    const int y = by + jy;
    const std::uint8_t* bg_row = background_.ptr<std::uint8_t>(y);
    for (int jx = 0; jx < bw; ++jx) {
      const int x = bx + jx;
      const std::uint8_t* bgp = bg_row + 3 * x;
      const Eigen::Vector3d bg(bgp[0], bgp[1], bgp[2]);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      bool covered = false;
      for (int s = 0; s < samples; ++s) {
        const detail::SceneGeometry& g = geometry_[static_cast<std::size_t>(s)];
        const detail::CornerSample* gs = grid.data() + static_cast<std::size_t>(s) * kStride * kStride;
        const detail::CornerSample& c00 = gs[jy * kStride + jx];
        const detail::CornerSample& c10 = gs[jy * kStride + jx + 1];
        const detail::CornerSample& c01 = gs[(jy + 1) * kStride + jx];
        const detail::CornerSample& c11 = gs[(jy + 1) * kStride + jx + 1];
        const int c = c00.cls;
        if (c == c10.cls && c == c01.cls && c == c11.cls) {
          // The four corners see the same surface; surfaces are convex (or cells of one),
          // so the whole pixel does: the mean of the corners' colours (shading is smooth).
          if (c == 0) {
            sum += bg;
          } else {
            sum += 0.25 * (c00.bgr + c10.bgr + c01.bgr + c11.bgr).cast<double>();
            covered = true;
          }
          continue;
        }
        covered = true;
        // An edge crosses the pixel: 16 samples, one in each cell of a 4x4 grid, at 16
        // distinct x and 16 distinct y offsets (N-rooks), so that a near-horizontal or
        // -vertical edge is resolved in sixteenths of a pixel, not quarters.
        Eigen::Vector3d sub = Eigen::Vector3d::Zero();
        for (int sy = 0; sy < kSub; ++sy)
          for (int sx = 0; sx < kSub; ++sx) {
            constexpr double kStep = 1.0 / (kSub * kSub);
            const Eigen::Vector3d ds = rays_.ray_at(x + (kSub * sx + sy + 0.5) * kStep - 0.5,
                                                    y + (kSub * sy + sx + 0.5) * kStep - 0.5);
            const detail::Hit hs = trace(ds, g, candidates);
            sub += hs.object < 0 ? bg : shade(hs, ds, g);
          }
        sum += sub * kSubWeight;
      }
      if (covered) write_pixel(x, y, sum, samples, gain, noise);
    }
  }
}

OTRACK_INLINE void SyntheticSource::compute_bounds(int samples) {
  for (int s = 0; s < samples; ++s) {
    const detail::SceneGeometry& g = geometry_[static_cast<std::size_t>(s)];
    auto& out = bounds_[static_cast<std::size_t>(s)];
    out.clear();
    for (const detail::SphereItem& sp : g.spheres) {
      detail::ObjectBounds b;
      const double dist = sp.centre.norm();
      b.valid = dist > sp.radius * 1.01;
      b.sphere = true;
      if (b.valid) {
        b.axis = sp.centre / dist;
        b.sin_a = sp.radius / dist;
        b.cos_a = std::sqrt(1.0 - b.sin_a * b.sin_a);
      }
      out.push_back(b);
    }
    for (const detail::PlaneItem& p : g.planes) {
      detail::ObjectBounds b;
      const double hy = p.kind == detail::PlaneKind::disc ? p.half_x : p.half_y;
      const std::array<Eigen::Vector3d, 4> corners{
          p.origin - p.half_x * p.ex - hy * p.ey, p.origin + p.half_x * p.ex - hy * p.ey,
          p.origin + p.half_x * p.ex + hy * p.ey, p.origin - p.half_x * p.ex + hy * p.ey};
      b.valid = true;
      std::array<Eigen::Vector2d, 4> v;
      for (std::size_t k = 0; k < 4; ++k) {
        if (corners[k].z() <= 1e-9) b.valid = false;
        v[k] = corners[k].head<2>() / corners[k].z();
      }
      if (b.valid) {
        double area = 0.0;
        for (std::size_t k = 0; k < 4; ++k) {
          const Eigen::Vector2d& a = v[k];
          const Eigen::Vector2d& c = v[(k + 1) % 4];
          area += a.x() * c.y() - c.x() * a.y();
        }
        const double sign = area >= 0.0 ? 1.0 : -1.0;
        for (std::size_t k = 0; k < 4; ++k) {
          const Eigen::Vector2d e = v[(k + 1) % 4] - v[k];
          const Eigen::Vector2d nrm = Eigen::Vector2d(-e.y(), e.x()).normalized() * sign;
          b.lines[k] = Eigen::Vector3d(nrm.x(), nrm.y(), -nrm.dot(v[k]));
        }
      }
      out.push_back(b);
    }
  }
}

}  // namespace otrack
