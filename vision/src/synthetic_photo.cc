#include "pebbledem/vision/synthetic_photo.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "image_io.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/check.h"
#include "pebbledem/core/error.h"
#include "pebbledem/vision/photo_set.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kSupersample = 4;  // per axis, for the true silhouette area

// Uniform doubles from a fully specified engine (std::uniform_real_distribution is not
// specified bit for bit across standard libraries; this is).
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  Vector3d UnitVector() {
    const double z = Uniform(-1.0, 1.0);
    const double phi = Uniform(0.0, 2.0 * kPi);
    const double s = std::sqrt(1.0 - z * z);
    return {s * std::cos(phi), s * std::sin(phi), z};
  }
  std::uint64_t Next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

// Value noise on the integer lattice, trilinear with smoothstep, in [0, 1].
double Hash01(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  std::uint64_t h = seed ^ 0x9E3779B97F4A7C15ULL;
  for (std::int64_t v : {x, y, z}) {
    h ^= static_cast<std::uint64_t>(v) + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
    h *= 0xBF58476D1CE4E5B9ULL;
    h ^= h >> 31;
  }
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

double ValueNoise(const Vector3d& p, std::uint64_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = static_cast<std::int64_t>(fx);
  const auto iy = static_cast<std::int64_t>(fy);
  const auto iz = static_cast<std::int64_t>(fz);
  auto smooth = [](double t) { return t * t * (3.0 - 2.0 * t); };
  const double tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  double result = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? tx : 1.0 - tx) * (dy ? ty : 1.0 - ty) * (dz ? tz : 1.0 - tz);
    result += w * Hash01(ix + dx, iy + dy, iz + dz, seed);
  }
  return result;
}

// Fractal sum of value noise, zero mean, roughly in [-1, 1].
double Fbm(const Vector3d& p, int octaves, std::uint64_t seed) {
  double sum = 0.0, amplitude = 1.0, norm = 0.0, frequency = 1.0;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * (ValueNoise(p * frequency, seed + static_cast<std::uint64_t>(o)) - 0.5);
    norm += amplitude;
    amplitude *= 0.5;
    frequency *= 2.03;
  }
  return 2.0 * sum / norm;
}

struct Mesh {
  std::vector<Vector3d> vertices;             // mm, body frame
  std::vector<Vector3d> normals;              // unit, per vertex
  std::vector<std::array<int, 3>> triangles;  // counter-clockwise seen from outside
};

// A smooth random field on the unit sphere: a few plane waves of low frequency.
class DeformationField {
 public:
  explicit DeformationField(std::uint64_t seed) {
    Random random(seed);
    for (auto& wave : waves_) {
      wave.direction = random.UnitVector();
      wave.frequency = random.Uniform(1.2, 3.2);
      wave.phase = random.Uniform(0.0, 2.0 * kPi);
      wave.amplitude = random.Uniform(0.5, 1.0) / wave.frequency;
    }
    double total = 0.0;
    for (const auto& wave : waves_) total += wave.amplitude;
    for (auto& wave : waves_) wave.amplitude /= total;
  }
  double operator()(const Vector3d& u) const {
    double value = 0.0;
    for (const auto& wave : waves_) {
      value += wave.amplitude * std::sin(wave.frequency * wave.direction.dot(u) + wave.phase);
    }
    return value;
  }

 private:
  struct Wave {
    Vector3d direction;
    double frequency = 1.0, phase = 0.0, amplitude = 0.0;
  };
  std::array<Wave, 7> waves_{};
};

Mesh BuildMesh(const SyntheticSolid& solid) {
  const int n_theta = 180, n_phi = 360;
  const double a = solid.length_mm / 2, b = solid.width_mm / 2, c = solid.height_mm / 2;
  const double e = solid.exponent;
  const DeformationField field(solid.seed * 7919 + 17);
  auto surface = [&](const Vector3d& u) {
    const double sum = std::pow(std::abs(u.x() / a), e) + std::pow(std::abs(u.y() / b), e) +
                       std::pow(std::abs(u.z() / c), e);
    const double r = std::pow(sum, -1.0 / e) * (1.0 + solid.roughness * field(u));
    Vector3d p = r * u;
    const double taper = 1.0 + solid.taper * std::clamp(p.x() / a, -1.0, 1.0);
    p.y() *= taper;
    p.z() *= taper;
    return p;
  };
  Mesh mesh;
  mesh.vertices.push_back(surface({0, 0, 1}));
  for (int i = 1; i < n_theta; ++i) {
    const double theta = kPi * i / n_theta;
    for (int j = 0; j < n_phi; ++j) {
      const double phi = 2.0 * kPi * j / n_phi;
      mesh.vertices.push_back(surface(
          {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)}));
    }
  }
  mesh.vertices.push_back(surface({0, 0, -1}));
  const int south = static_cast<int>(mesh.vertices.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * n_phi + (j % n_phi); };
  for (int j = 0; j < n_phi; ++j) {
    mesh.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
    mesh.triangles.push_back({south, ring(n_theta - 1, j + 1), ring(n_theta - 1, j)});
  }
  for (int i = 1; i + 1 < n_theta; ++i) {
    for (int j = 0; j < n_phi; ++j) {
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  mesh.normals.assign(mesh.vertices.size(), Vector3d::Zero());
  for (const auto& t : mesh.triangles) {
    const Vector3d n = (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                           .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int k : t) mesh.normals[k] += n;
  }
  for (auto& n : mesh.normals) n.normalize();
  return mesh;
}

double MeshVolume(const Mesh& mesh) {
  double six_v = 0.0;
  for (const auto& t : mesh.triangles) {
    six_v += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  }
  return std::abs(six_v) / 6.0;
}

// The view's axes in the body frame: u to the right, v up, d towards the camera (u x v = d).
struct ViewAxes {
  Vector3d u, v, d;
};
ViewAxes AxesOf(View view) {
  switch (view) {
    case View::kFront:
      return {Vector3d::UnitX(), Vector3d::UnitZ(), -Vector3d::UnitY()};
    case View::kLeft:
      return {Vector3d::UnitY(), Vector3d::UnitZ(), Vector3d::UnitX()};
    case View::kTop:
      return {Vector3d::UnitX(), Vector3d::UnitY(), Vector3d::UnitZ()};
  }
  return {};
}

// Orthographic projection of the body into the photograph: pixel x to the right, y down.
struct Placement {
  ViewAxes axes;
  double cos_a = 1.0, sin_a = 0.0;  // in-plane rotation
  double cx = 0.0, cy = 0.0;        // pixel position of the body origin
  double px_per_mm = 1.0;
  Eigen::Vector3d Project(const Vector3d& p) const {  // (x_px, y_px, depth_mm)
    const double u = p.dot(axes.u), v = p.dot(axes.v);
    return {cx + (cos_a * u - sin_a * v) * px_per_mm,
            cy - (sin_a * u + cos_a * v) * px_per_mm,
            p.dot(axes.d)};
  }
  // A body-frame direction in the photograph's frame: x right, y up, z towards the camera.
  Vector3d Direction(const Vector3d& n) const {
    const double u = n.dot(axes.u), v = n.dot(axes.v);
    return {cos_a * u - sin_a * v, sin_a * u + cos_a * v, n.dot(axes.d)};
  }
};

// Calls visit(x, y, w0, w1, w2) for each sample centre (x + 0.5, y + 0.5) / scale inside the
// triangle, for front-facing triangles only (a closed surface's silhouette is covered by them).
template <class Visit>
void RasterTriangle(const Vector3d& p0,
                    const Vector3d& p1,
                    const Vector3d& p2,
                    int width,
                    int height,
                    int scale,
                    Visit&& visit) {
  // In pixel coordinates (y down) a triangle facing the camera is clockwise.
  const double area = (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p1.y() - p0.y()) * (p2.x() - p0.x());
  if (area >= 0.0) return;
  const double s = scale;
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p0.x(), p1.x(), p2.x()}) * s)));
  const int x1 =
      std::min(width - 1, static_cast<int>(std::ceil(std::max({p0.x(), p1.x(), p2.x()}) * s)));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p0.y(), p1.y(), p2.y()}) * s)));
  const int y1 =
      std::min(height - 1, static_cast<int>(std::ceil(std::max({p0.y(), p1.y(), p2.y()}) * s)));
  for (int y = y0; y <= y1; ++y) {
    const double sy = (y + 0.5) / s;
    for (int x = x0; x <= x1; ++x) {
      const double sx = (x + 0.5) / s;
      const double w0 = ((p1.x() - sx) * (p2.y() - sy) - (p1.y() - sy) * (p2.x() - sx)) / area;
      const double w1 = ((p2.x() - sx) * (p0.y() - sy) - (p2.y() - sy) * (p0.x() - sx)) / area;
      const double w2 = 1.0 - w0 - w1;
      if (w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) visit(x, y, w0, w1, w2);
    }
  }
}

struct GBuffer {
  cv::Mat1f depth;     // -inf where no pebble
  cv::Mat3f normal;    // photo frame
  cv::Mat3f position;  // body frame, mm (for the stone texture)
  cv::Mat1b id;        // which pebble (1, 2), 0 for backdrop
};

void RenderBody(const Mesh& mesh, const Placement& placement, std::uint8_t body, GBuffer& g) {
  std::vector<Vector3d> projected(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    projected[i] = placement.Project(mesh.vertices[i]);
  }
  for (const auto& t : mesh.triangles) {
    RasterTriangle(
        projected[t[0]],
        projected[t[1]],
        projected[t[2]],
        g.depth.cols,
        g.depth.rows,
        1,
        [&](int x, int y, double w0, double w1, double w2) {
          const double depth =
              w0 * projected[t[0]].z() + w1 * projected[t[1]].z() + w2 * projected[t[2]].z();
          if (depth <= static_cast<double>(g.depth(y, x))) return;
          g.depth(y, x) = static_cast<float>(depth);
          const Vector3d n = placement
                                 .Direction(w0 * mesh.normals[t[0]] + w1 * mesh.normals[t[1]] +
                                            w2 * mesh.normals[t[2]])
                                 .normalized();
          const Vector3d p =
              w0 * mesh.vertices[t[0]] + w1 * mesh.vertices[t[1]] + w2 * mesh.vertices[t[2]];
          g.normal(y, x) = cv::Vec3f(
              static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()));
          g.position(y, x) = cv::Vec3f(
              static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
          g.id(y, x) = body;
        });
  }
}

// Area (pixels) of the silhouette from kSupersample^2 samples per pixel.
double SupersampledArea(const Mesh& mesh, const Placement& placement, int width, int height) {
  std::vector<Vector3d> projected(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    projected[i] = placement.Project(mesh.vertices[i]);
  }
  cv::Mat1b cover(height * kSupersample, width * kSupersample, std::uint8_t{0});
  for (const auto& t : mesh.triangles) {
    RasterTriangle(projected[t[0]],
                   projected[t[1]],
                   projected[t[2]],
                   cover.cols,
                   cover.rows,
                   kSupersample,
                   [&](int x, int y, double, double, double) { cover(y, x) = 1; });
  }
  return cv::countNonZero(cover) / double(kSupersample * kSupersample);
}

struct Bounds {
  double min_x, max_x, min_y, max_y;
};
Bounds ProjectedBounds(const Mesh& mesh, const Placement& placement) {
  Bounds b{1e300, -1e300, 1e300, -1e300};
  for (const auto& v : mesh.vertices) {
    const Vector3d p = placement.Project(v);
    b.min_x = std::min(b.min_x, p.x());
    b.max_x = std::max(b.max_x, p.x());
    b.min_y = std::min(b.min_y, p.y());
    b.max_y = std::max(b.max_y, p.y());
  }
  return b;
}

// Smooth random field over the image, zero mean, unit-ish amplitude, at a given feature size.
cv::Mat1d SmoothNoise(int width, int height, double feature_px, cv::RNG& rng) {
  const int w = std::max(2, static_cast<int>(width / feature_px) + 2);
  const int h = std::max(2, static_cast<int>(height / feature_px) + 2);
  cv::Mat1d coarse(h, w);
  rng.fill(coarse, cv::RNG::NORMAL, 0.0, 1.0);
  cv::Mat1d fine;
  cv::resize(coarse, fine, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
  return fine;
}

struct Look {
  Vector3d light;               // photo frame, unit, towards the light
  std::array<double, 3> stone;  // albedo, BGR
  std::array<double, 3> backdrop;
  double illumination_tilt;  // fraction of light lost across the frame
};

cv::Mat RenderPhoto(const GBuffer& g,
                    const PhotoConditions& conditions,
                    const Look& look,
                    double shadow_reach_px,
                    std::uint64_t texture_seed,
                    cv::RNG& rng,
                    const std::vector<std::array<double, 3>>& specks) {
  const int width = g.depth.cols, height = g.depth.rows;
  const bool dark = conditions.backdrop == Backdrop::kDarkCloth;  // grey card: a smooth sheet
  // Backdrop texture: slow shading of the sheet and fine fibres (paper) or a weave (cloth).
  const cv::Mat1d slow = SmoothNoise(width, height, 180.0, rng);
  const cv::Mat1d fibre = SmoothNoise(width, height, 2.5, rng);
  const cv::Mat1d blotch = SmoothNoise(width, height, 14.0, rng);
  // Shadows: the cast shadow is the silhouette displaced away from the light and blurred; the
  // contact shadow a short, dark halo where the pebble meets the sheet.
  const cv::Mat covered = g.id > 0;
  cv::Mat1d silhouette;
  covered.convertTo(silhouette, CV_64F, 1.0 / 255.0);
  const Eigen::Vector2d away = -Eigen::Vector2d(look.light.x(), -look.light.y()).normalized();
  cv::Mat1d cast;
  if (conditions.lamp_elevation_deg) {
    // The silhouette swept away from the lamp over the shadow's reach, a shift per pixel.
    cast = silhouette.clone();
    const int n = std::max(1, static_cast<int>(std::ceil(shadow_reach_px)));
    for (int k = 1; k <= n; ++k) {
      const double t = shadow_reach_px * k / n;
      const cv::Matx23d shift(1, 0, away.x() * t, 0, 1, away.y() * t);
      cv::Mat1d moved;
      cv::warpAffine(silhouette, moved, shift, silhouette.size());
      cast = cv::max(cast, moved);
    }
  } else {
    const cv::Matx23d shift(
        1, 0, away.x() * conditions.shadow_offset_px, 0, 1, away.y() * conditions.shadow_offset_px);
    cv::warpAffine(silhouette, cast, shift, silhouette.size());
  }
  cv::GaussianBlur(cast, cast, cv::Size(), conditions.shadow_blur_px);
  cv::Mat1d contact;
  cv::GaussianBlur(silhouette, contact, cv::Size(), conditions.contact_shadow_px);

  const Eigen::Vector2d tilt_dir(look.light.x(), -look.light.y());
  const double diag = std::hypot(width, height);
  const double exposure = 250.0;
  cv::Mat3f photo(height, width);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double rx = (x - width / 2.0) / diag, ry = (y - height / 2.0) / diag;
      const double illumination =
          (1.0 - 0.5 * (rx * rx + ry * ry)) *
          (1.0 + look.illumination_tilt * (rx * tilt_dir.x() + ry * tilt_dir.y()) * 2.0);
      cv::Vec3f value;
      if (g.id(y, x) > 0) {
        const cv::Vec3f n = g.normal(y, x);
        const Vector3d normal = Eigen::Vector3f(n[0], n[1], n[2]).cast<double>();
        const cv::Vec3f q = g.position(y, x);
        const Vector3d p = Eigen::Vector3f(q[0], q[1], q[2]).cast<double>();
        const double lambert = std::max(0.0, normal.dot(look.light));
        const Vector3d half = (look.light + Vector3d::UnitZ()).normalized();
        const double specular = 0.06 * std::pow(std::max(0.0, normal.dot(half)), 24.0);
        // Stone: mottling at a few millimetres, grain below a millimetre, a few pale specks.
        const double mottle = Fbm(p / 6.0, 3, texture_seed);
        const double grain = Fbm(p / 0.35, 2, texture_seed + 101);
        const double speck = ValueNoise(p / 0.5, texture_seed + 202) > 0.93 ? 0.25 : 0.0;
        const double texture = 1.0 + 0.16 * mottle + 0.07 * grain + speck;
        const double shade = 0.40 + 0.60 * lambert;  // diffuse room light + the lamp
        for (int c = 0; c < 3; ++c) {
          value[c] = static_cast<float>(exposure * illumination *
                                        (look.stone[c] * texture * shade + specular));
        }
      } else {
        double texture;
        if (dark) {
          const double weave = std::sin(x * 1.3) * std::sin(y * 1.3);
          texture =
              1.0 + 0.05 * slow(y, x) + 0.10 * fibre(y, x) + 0.08 * weave + 0.10 * blotch(y, x);
        } else {
          texture = 1.0 + 0.025 * slow(y, x) + 0.012 * fibre(y, x) + 0.01 * blotch(y, x);
        }
        const double shadow = (1.0 - conditions.shadow_strength * cast(y, x)) *
                              (1.0 - conditions.contact_shadow_strength * contact(y, x));
        for (int c = 0; c < 3; ++c) {
          value[c] =
              static_cast<float>(exposure * illumination * look.backdrop[c] * texture * shadow);
        }
      }
      photo(y, x) = value;
    }
  }
  for (const auto& s : specks) {  // dust and crumbs on the sheet
    cv::circle(photo,
               cv::Point(static_cast<int>(s[0]), static_cast<int>(s[1])),
               static_cast<int>(s[2]),
               cv::Scalar::all(dark ? 150.0 : 70.0),
               cv::FILLED,
               cv::LINE_AA);
  }
  cv::GaussianBlur(photo, photo, cv::Size(), 0.8);  // the lens
  cv::Mat3f noise(photo.size());
  rng.fill(noise, cv::RNG::NORMAL, 0.0, conditions.noise_sigma);
  photo += noise;
  cv::Mat out;
  if (conditions.color) {
    photo.convertTo(out, CV_8UC3);
  } else {
    cv::Mat grey;
    cv::cvtColor(photo, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(out, CV_8U);
  }
  return out;
}

std::string FormatScale(const PhotoConditions& conditions,
                        const std::array<double, 3>& mm_per_px,
                        const SyntheticTruth& truth) {
  switch (conditions.scale_record) {
    case ScaleRecord::kGlobal:
      return fmt::format("mm_per_pixel = {}\n", mm_per_px[0]);
    case ScaleRecord::kPerView:
      return fmt::format("[mm_per_pixel]\nfront = {}\nleft = {}\ntop = {}\n",
                         mm_per_px[0],
                         mm_per_px[1],
                         mm_per_px[2]);
    case ScaleRecord::kMeasured:
      // As read from a caliper, to a tenth of a millimetre.
      return fmt::format(
          "[dimensions]\nlength_mm = {:.1f}\nwidth_mm = {:.1f}\nheight_mm = {:.1f}\n",
          truth.length_mm,
          truth.width_mm,
          truth.height_mm);
  }
  return {};
}

}  // namespace

SyntheticTruth WriteSyntheticPhotoSet(const std::string& id,
                                      const SyntheticSolid& solid,
                                      const PhotoConditions& conditions,
                                      const fs::path& folder) {
  if (conditions.width_px < 64 || conditions.height_px < 64) {
    throw Error::BadValue(id,
                          "width_px, height_px",
                          fmt::format("{} x {}", conditions.width_px, conditions.height_px),
                          "at least 64 x 64");
  }
  const Mesh mesh = BuildMesh(solid);
  SyntheticTruth truth;
  Vector3d lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  truth.length_mm = hi.x() - lo.x();
  truth.width_mm = hi.y() - lo.y();
  truth.height_mm = hi.z() - lo.z();
  truth.volume_mm3 = MeshVolume(mesh);

  Random random(conditions.seed * 104729 + 3);
  std::array<double, 3> mm_per_px{};
  mm_per_px.fill(conditions.mm_per_pixel);
  if (conditions.scale_record == ScaleRecord::kPerView) {
    mm_per_px = {
        conditions.mm_per_pixel, conditions.mm_per_pixel * 0.94, conditions.mm_per_pixel * 1.06};
  }
  const double light_azimuth = random.Uniform(0.0, 2.0 * kPi);
  double light_elevation = random.Uniform(0.55, 0.85);  // from the camera axis, rad
  if (conditions.lamp_elevation_deg) {
    light_elevation = (90.0 - *conditions.lamp_elevation_deg) * kPi / 180.0;
  }
  Look look;
  look.light = Vector3d(std::cos(light_azimuth) * std::sin(light_elevation),
                        std::sin(light_azimuth) * std::sin(light_elevation),
                        std::cos(light_elevation));
  look.illumination_tilt = random.Uniform(0.05, 0.12);
  const bool dark = conditions.backdrop == Backdrop::kDarkCloth;
  const double drawn = dark ? random.Uniform(0.62, 0.72) : random.Uniform(0.36, 0.52);
  const double stone = conditions.stone_albedo.value_or(drawn);
  const double drawn_warmth = random.Uniform(-0.06, 0.08);  // drawn always: the same draws follow
  const double warmth = conditions.stone_warmth.value_or(drawn_warmth);
  look.stone = {stone * (1.0 - warmth), stone, stone * (1.0 + warmth)};
  switch (conditions.backdrop) {
    case Backdrop::kPaper:
      look.backdrop = {0.84, 0.86, 0.87};
      break;
    case Backdrop::kDarkCloth:
      look.backdrop = {0.21, 0.19, 0.18};
      break;
    case Backdrop::kGreyCard:
      look.backdrop = {0.47, 0.48, 0.50};
      break;
  }

  fs::create_directories(folder / "truth");
  const std::string ext = conditions.jpeg ? ".jpg" : ".png";
  for (View view : kAllViews) {
    const auto k = static_cast<std::size_t>(view);
    Placement placement;
    placement.axes = AxesOf(view);
    placement.px_per_mm = 1.0 / mm_per_px[k];
    const double alpha_deg = conditions.rotation_deg[k].value_or(random.Uniform(-180.0, 180.0));
    placement.cos_a = std::cos(alpha_deg * kPi / 180.0);
    placement.sin_a = std::sin(alpha_deg * kPi / 180.0);
    const Bounds b = ProjectedBounds(mesh, placement);
    // The lamp's shadow reaches the pebble's height (its depth in this view) / tan(elevation).
    const double depth_mm = std::abs((hi - lo).dot(placement.axes.d));
    const double reach_px =
        conditions.lamp_elevation_deg
            ? depth_mm / std::tan(*conditions.lamp_elevation_deg * kPi / 180.0) / mm_per_px[k]
            : conditions.shadow_offset_px;
    // (A long shadow may leave the frame, as in a photograph; the pebble does not.)
    const double margin = 24.0 + std::min(reach_px, 40.0) + 2.0 * conditions.shadow_blur_px;
    const double free_x = conditions.width_px - (b.max_x - b.min_x) - 2 * margin;
    const double free_y = conditions.height_px - (b.max_y - b.min_y) - 2 * margin;
    const double ux = random.Uniform(), uy = random.Uniform();
    if (conditions.center_px[k]) {
      placement.cx = (*conditions.center_px[k])[0];
      placement.cy = (*conditions.center_px[k])[1];
    } else {
      if (free_x < 0 || free_y < 0) {
        throw Error::BadValue(id,
                              "mm_per_pixel",
                              fmt::format("{}", mm_per_px[k]),
                              "a scale at which the pebble fits the frame with a margin");
      }
      placement.cx = margin - b.min_x + ux * free_x;
      placement.cy = margin - b.min_y + uy * free_y;
    }
    GBuffer g;
    g.depth = cv::Mat1f(
        conditions.height_px, conditions.width_px, -std::numeric_limits<float>::infinity());
    g.normal = cv::Mat3f(conditions.height_px, conditions.width_px, cv::Vec3f(0, 0, 0));
    g.position = cv::Mat3f(conditions.height_px, conditions.width_px, cv::Vec3f(0, 0, 0));
    g.id = cv::Mat1b(conditions.height_px, conditions.width_px, std::uint8_t{0});
    const bool empty = view == View::kFront && conditions.empty_front;
    if (!empty) RenderBody(mesh, placement, 1, g);
    auto& vt = truth.views[k];
    vt.rotation_deg = alpha_deg;
    vt.length_mm = (hi - lo).dot(placement.axes.u.cwiseAbs());
    vt.height_mm = (hi - lo).dot(placement.axes.v.cwiseAbs());
    vt.silhouette_area_mm2 =
        empty ? 0.0
              : SupersampledArea(mesh, placement, conditions.width_px, conditions.height_px) *
                    mm_per_px[k] * mm_per_px[k];
    const cv::Mat true_mask = g.id > 0;
    if (view == View::kFront && conditions.second_object_in_front) {
      Placement other = placement;
      const double other_deg = alpha_deg + 70.0;
      other.cos_a = std::cos(other_deg * kPi / 180.0);
      other.sin_a = std::sin(other_deg * kPi / 180.0);
      other.cx = placement.cx < conditions.width_px / 2.0 ? conditions.width_px * 0.78
                                                          : conditions.width_px * 0.22;
      other.cy = conditions.height_px / 2.0;
      RenderBody(mesh, other, 2, g);
    }
    std::vector<std::array<double, 3>> specks;
    cv::Mat1b near;  // crumbs lie on the sheet, not on the pebble or right beside it
    cv::dilate(true_mask, near, cv::Mat(), cv::Point(-1, -1), 12);
    const int n_specks = 3 + static_cast<int>(random.Uniform() * 5);
    for (int s = 0; s < n_specks; ++s) {
      const double sx = random.Uniform(10, conditions.width_px - 10);
      const double sy = random.Uniform(10, conditions.height_px - 10);
      const double sr = random.Uniform(1.0, 3.5);
      const int ix = static_cast<int>(sx), iy = static_cast<int>(sy);
      if (near(iy, ix) == 0) specks.push_back({sx, sy, sr});
    }
    cv::RNG rng(conditions.seed * 31 + k + 1);
    const cv::Mat photo =
        RenderPhoto(g, conditions, look, reach_px, solid.seed * 131 + 7, rng, specks);
    std::vector<int> params;
    if (conditions.jpeg) params = {cv::IMWRITE_JPEG_QUALITY, conditions.jpeg_quality};
    WriteImage(folder / (std::string(ToString(view)) + ext), photo, params);
    WriteImage(folder / "truth" / (std::string(ToString(view)) + "_mask.png"),
               true_mask,
               {cv::IMWRITE_PNG_BILEVEL, 1});
  }

  WriteTextAtomically(folder / "pebble.toml",
                      fmt::format("# Rendered by pebbledem's synthetic photo renderer; ground "
                                  "truth in truth.json.\nid = \"{}\"\n{}",
                                  id,
                                  FormatScale(conditions, mm_per_px, truth)));
  nlohmann::ordered_json j;
  j["format_version"] = 1;
  j["id"] = id;
  j["solid"] = {{"length_mm", solid.length_mm},
                {"width_mm", solid.width_mm},
                {"height_mm", solid.height_mm},
                {"exponent", solid.exponent},
                {"roughness", solid.roughness},
                {"taper", solid.taper},
                {"seed", solid.seed}};
  j["photo_seed"] = conditions.seed;
  j["dimensions_mm"] = {
      {"length", truth.length_mm}, {"width", truth.width_mm}, {"height", truth.height_mm}};
  j["volume_mm3"] = truth.volume_mm3;
  for (View view : kAllViews) {
    const auto& vt = truth.views[static_cast<std::size_t>(view)];
    j["views"][std::string(ToString(view))] = {
        {"length_mm", vt.length_mm},
        {"height_mm", vt.height_mm},
        {"silhouette_area_mm2", vt.silhouette_area_mm2},
        {"mm_per_pixel", mm_per_px[static_cast<std::size_t>(view)]},
        {"rotation_deg", vt.rotation_deg},
        {"mask", fmt::format("truth/{}_mask.png", ToString(view))}};
  }
  WriteTextAtomically(folder / "truth.json", j.dump(2) + "\n");
  return truth;
}

namespace {

// The desk-lamp catalogues' photographs: colour JPEGs at 0.085 mm a pixel, each view's scale
// recorded, the photo seed the solid's.
PhotoConditions DeskLampPhoto(std::uint64_t seed) {
  PhotoConditions p;
  p.mm_per_pixel = 0.085;
  p.jpeg = true;
  p.color = true;
  p.scale_record = ScaleRecord::kPerView;
  p.seed = seed;
  return p;
}

}  // namespace

std::vector<SyntheticSample> LampCatalogue() {
  std::vector<SyntheticSample> c;
  const Backdrop backdrops[] = {Backdrop::kPaper, Backdrop::kGreyCard, Backdrop::kDarkCloth};
  const char* names[] = {"paper", "card", "felt"};
  const double albedos[] = {0.15, 0.3, 0.45, 0.6, 0.75, 0.22, 0.52, 0.68};
  for (int i = 0; i < 24; ++i) {
    const int b = i % 3;
    SyntheticSample s;
    s.id = fmt::format("lamp-{:02d}-{}", i + 1, names[b]);
    // Aspect ratios across the catalogue's range, a little rough.
    s.solid.length_mm = 30.0 + 2.0 * (i % 8);
    s.solid.width_mm = s.solid.length_mm * (0.6 + 0.04 * (i % 7));
    s.solid.height_mm = s.solid.width_mm * (0.45 + 0.05 * (i % 6));
    s.solid.exponent = 2.0 + 0.1 * (i % 5);
    s.solid.roughness = 0.04 + 0.01 * (i % 4);
    s.solid.taper = 0.0;
    s.solid.seed = static_cast<std::uint64_t>(300 + i);
    s.photo = DeskLampPhoto(s.solid.seed);
    s.photo.backdrop = backdrops[b];
    s.photo.stone_albedo = albedos[i % 8];
    s.photo.lamp_elevation_deg = 30.0 + 40.0 * ((i * 7) % 24) / 23.0;
    s.photo.shadow_strength = 0.5 + 0.2 * ((i * 5) % 24) / 23.0;
    s.photo.shadow_blur_px = 3.0 + 5.0 * ((i * 11) % 24) / 23.0;
    s.photo.noise_sigma = 3.0;
    c.push_back(s);
  }
  return c;
}

std::vector<SyntheticSample> HardCatalogue() {
  std::vector<SyntheticSample> c;
  for (int i = 0; i < 6; ++i) {
    SyntheticSample s;
    const bool felt = i >= 4;
    s.id = fmt::format("hard-{:02d}-{}", i + 1, felt ? "felt" : (i == 3 ? "paper" : "card"));
    s.solid.length_mm = 32.0 + 3.0 * i;
    s.solid.width_mm = 24.0 + 1.5 * i;
    s.solid.height_mm = 15.0 + i;
    s.solid.exponent = 2.0 + 0.15 * i;
    s.solid.roughness = 0.05;
    s.solid.taper = 0.0;
    s.solid.seed = static_cast<std::uint64_t>(400 + i);
    s.photo = DeskLampPhoto(s.solid.seed);
    s.photo.backdrop =
        felt ? Backdrop::kDarkCloth : (i == 3 ? Backdrop::kPaper : Backdrop::kGreyCard);
    s.photo.stone_albedo = felt ? 0.38 + 0.06 * (i - 4) : (i == 3 ? 0.7 : 0.45 + 0.03 * i);
    s.photo.stone_warmth = felt ? 0.0 : 0.02;
    s.photo.lamp_elevation_deg = felt ? 45.0 + 8.0 * (i - 4) : 62.0 + 2.0 * i;
    s.photo.shadow_strength = 0.5;
    s.photo.shadow_blur_px = 5.0;
    s.photo.contact_shadow_px = felt ? 2.5 : 5.0 + 0.5 * i;
    s.photo.contact_shadow_strength = felt ? 0.25 : 0.5;
    s.photo.noise_sigma = 3.0;
    c.push_back(s);
  }
  return c;
}

}  // namespace pebbledem::vision
