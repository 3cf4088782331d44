#pragma once
// A renderer of photo sets from known solids, so the vision stage can be checked against exact
// answers (style.md: "synthetic inputs with known answers"). It makes what a researcher gets when
// photographing a pebble on a sheet: orthographic views of a shaded solid with a textured stone
// surface, a soft cast shadow and a contact shadow on a paper-like (or dark cloth) backdrop,
// uneven light, optical blur, sensor noise, PNG or JPEG, the pebble anywhere in the frame at any
// in-plane rotation. Everything is drawn from the seeds, so the same description gives the same
// files.
//
// The solid is a superellipsoid |x/a|^e + |y/b|^e + |z/c|^e = 1 (e = 2: an ellipsoid), optionally
// deformed by a smooth random field on the sphere (pebble-like) and tapered along X (egg-like),
// tessellated finely (sag under 0.02 px at the rendered sizes). The ground truth is measured on
// that mesh: extents along the body axes, enclosed volume, and each view's silhouette (a mask at
// pixel centres and its area from 4 x 4 supersampling).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace pebbledem::vision {

struct SyntheticSolid {
  double length_mm = 40.0;  // nominal extent along X before deformation
  double width_mm = 28.0;   // along Y
  double height_mm = 18.0;  // along Z
  double exponent = 2.0;    // superellipsoid exponent e (2: ellipsoid; larger: boxier)
  double roughness = 0.0;   // relative amplitude of the smooth random deformation (0.05: pebble)
  double taper = 0.0;       // egg-like taper: radius scaled by (1 + taper * x / a) across X
  std::uint64_t seed = 1;   // drives the deformation field and the stone texture
};

enum class Backdrop { kPaper, kDarkCloth, kGreyCard };

// How the scale is written into pebble.toml (design.md, "Contracts between stages").
enum class ScaleRecord { kGlobal, kPerView, kMeasured };

struct PhotoConditions {
  int width_px = 960;
  int height_px = 720;
  double mm_per_pixel = 0.08;
  Backdrop backdrop = Backdrop::kPaper;
  ScaleRecord scale_record = ScaleRecord::kGlobal;
  double shadow_strength = 0.35;   // fraction of the light removed in the cast shadow's umbra
  double shadow_offset_px = 12.0;  // cast shadow displacement, away from the light
  double shadow_blur_px = 9.0;     // Gaussian sigma of the penumbra
  // A desk lamp at this elevation above the sheet (degrees, 30-70): the cast shadow is the
  // pebble's silhouette swept away from the light by its height / tan(elevation), so it starts
  // at the pebble's outline on the side away from the light (where the pebble's own surface is
  // in shade too), its penumbra shadow_blur_px; shadow_offset_px is then unused. Unset: the
  // shadow is the silhouette displaced by shadow_offset_px (a far light, the shipped samples).
  std::optional<double> lamp_elevation_deg;
  // The stone's albedo (0.1 dark basalt to 0.8 pale limestone); unset: drawn for the backdrop.
  std::optional<double> stone_albedo;
  // Its warmth: red down and blue up by this fraction (0: a neutral grey stone, of the
  // backdrop's own chromaticity on grey card); unset: drawn in [-0.06, 0.08].
  std::optional<double> stone_warmth;
  // The contact shadow where the pebble meets the sheet: the silhouette blurred by this sigma
  // (px), darkening the sheet by up to this fraction (half of it at the outline). A broad, deep
  // one (6 px, 0.5) is the dark band a pebble's underside leaves round it under a soft light.
  double contact_shadow_px = 2.5;
  double contact_shadow_strength = 0.25;
  double noise_sigma = 2.5;  // sensor noise, grey levels (of 255)
  bool color = true;         // false: an 8-bit grey image
  bool jpeg = true;          // false: PNG
  int jpeg_quality = 90;
  std::uint64_t seed = 1;  // rotation, position, light, backdrop texture and noise
  // Overrides for tests: in-plane rotation (degrees) and centre (pixels) per view.
  std::array<std::optional<double>, 3> rotation_deg{};
  std::array<std::optional<std::array<double, 2>>, 3> center_px{};
  // Test cases: a second pebble of the same size beside the first in the front view; a front
  // view with nothing on the backdrop.
  bool second_object_in_front = false;
  bool empty_front = false;
};

struct SyntheticViewTruth {
  double length_mm = 0.0;  // extent along the view's horizontal body axis (front, top: X; left: Y)
  double height_mm = 0.0;  // along its vertical body axis (front, left: Z; top: Y)
  double silhouette_area_mm2 = 0.0;
  double rotation_deg = 0.0;  // in-plane rotation used
};

struct SyntheticTruth {
  double length_mm = 0.0;  // extents of the mesh along X, Y, Z
  double width_mm = 0.0;
  double height_mm = 0.0;
  double volume_mm3 = 0.0;                    // enclosed by the mesh
  std::array<SyntheticViewTruth, 3> views{};  // indexed by View
};

// Writes front, left and top images, pebble.toml, truth.json and truth/<view>_mask.png into
// `folder` (created if missing), each file atomically. Returns the ground truth it wrote.
// A photo set to render: its id, the solid and the photographs' conditions.
struct SyntheticSample {
  std::string id;
  SyntheticSolid solid;
  PhotoConditions photo;
};

// Photographs as a desk lamp makes them: 24 pebbles of stone from dark basalt to pale limestone
// (albedo 0.15-0.75) on white paper, grey card and dark felt, colour JPEGs lit by a lamp at 30-70
// degrees whose soft shadow (penumbra 3-8 px) starts at the pebble's outline, sensor noise and
// vignetting. The vision stage's yardstick for photographs it was not tuned on
// (`render_photosets OUT --catalogue lamp`; tests/vision/lamp_catalogue_slow_test.cc).
std::vector<SyntheticSample> LampCatalogue();

// Photographs the lamp catalogue does not make: 6 neutral stones (no colour of their own) whose
// shaded side meets their shadow with a broad, deep contact shadow round them, on grey card and
// paper, and neutral grey stones on dark felt that differ from it in brightness, not colour
// (`render_photosets OUT --catalogue hard`; tests/vision/lamp_catalogue_slow_test.cc).
std::vector<SyntheticSample> HardCatalogue();

SyntheticTruth WriteSyntheticPhotoSet(const std::string& id,
                                      const SyntheticSolid& solid,
                                      const PhotoConditions& conditions,
                                      const std::filesystem::path& folder);

}  // namespace pebbledem::vision
