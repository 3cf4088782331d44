// Renders the shipped sample photo sets (samples/photosets/) from known solids, with their
// ground truth. Deterministic: the same catalogue gives the same files.
//   render_photosets OUT_FOLDER [--only ID]
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "pebbledem/core/error.h"
#include "pebbledem/vision/synthetic_photo.h"

namespace {
using pebbledem::vision::Backdrop;
using pebbledem::vision::PhotoConditions;
using pebbledem::vision::ScaleRecord;
using pebbledem::vision::SyntheticSolid;

using Sample = pebbledem::vision::SyntheticSample;

SyntheticSolid Solid(
    double l, double w, double h, double e, double rough, double taper, std::uint64_t seed) {
  SyntheticSolid s;
  s.length_mm = l;
  s.width_mm = w;
  s.height_mm = h;
  s.exponent = e;
  s.roughness = rough;
  s.taper = taper;
  s.seed = seed;
  return s;
}

PhotoConditions Photo(double mm_per_px, bool jpeg, ScaleRecord scale, std::uint64_t seed) {
  PhotoConditions p;
  p.mm_per_pixel = mm_per_px;
  p.jpeg = jpeg;
  p.color = jpeg;  // the PNG sets are grey, as from a monochrome camera (and smaller)
  p.scale_record = scale;
  p.seed = seed;
  return p;
}

// Aspect ratios span the range: width/length 0.55-0.9, height/width 0.4-0.85.
std::vector<Sample> Catalogue() {
  std::vector<Sample> c;
  c.push_back({"ellipsoid-01",
               Solid(42, 30, 21, 2.0, 0, 0, 11),
               Photo(0.090, true, ScaleRecord::kGlobal, 101)});
  c.push_back({"ellipsoid-02",
               Solid(36, 21, 16, 2.0, 0, 0, 12),
               Photo(0.075, false, ScaleRecord::kPerView, 102)});
  c.push_back({"ellipsoid-03",
               Solid(30, 26, 11.5, 2.0, 0, 0, 13),
               Photo(0.065, true, ScaleRecord::kMeasured, 103)});
  c.push_back({"superellipsoid-01",
               Solid(40, 29, 18, 2.6, 0, 0, 14),
               Photo(0.085, true, ScaleRecord::kGlobal, 104)});
  c.push_back({"superellipsoid-02",
               Solid(34, 25, 12, 3.2, 0, 0, 15),
               Photo(0.072, false, ScaleRecord::kGlobal, 105)});
  c.push_back({"superellipsoid-03",
               Solid(45, 26, 19, 2.3, 0, 0, 16),
               Photo(0.095, true, ScaleRecord::kMeasured, 106)});
  c.push_back({"pebble-01",
               Solid(38, 27, 17, 2.2, 0.06, 0, 17),
               Photo(0.080, true, ScaleRecord::kGlobal, 107)});
  c.push_back({"pebble-02",
               Solid(28, 24, 19, 2.4, 0.08, 0, 18),
               Photo(0.060, true, ScaleRecord::kPerView, 108)});
  c.push_back({"pebble-03",
               Solid(44, 27, 15, 2.1, 0.05, 0.12, 19),
               Photo(0.092, true, ScaleRecord::kGlobal, 109)});
  c.push_back({"pebble-04",
               Solid(33, 20, 9.5, 2.5, 0.07, 0, 20),
               Photo(0.070, false, ScaleRecord::kMeasured, 110)});
  Sample dark{"hard-dark-cloth",
              Solid(36, 28, 18, 2.3, 0.06, 0, 21),
              Photo(0.076, true, ScaleRecord::kGlobal, 111)};
  dark.photo.backdrop = Backdrop::kDarkCloth;
  c.push_back(dark);
  Sample shadow{"hard-strong-shadow",
                Solid(40, 30, 16, 2.2, 0.07, 0, 22),
                Photo(0.085, true, ScaleRecord::kGlobal, 112)};
  shadow.photo.shadow_strength = 0.55;
  shadow.photo.shadow_offset_px = 22;
  shadow.photo.shadow_blur_px = 5;
  c.push_back(shadow);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Render pebbledem's sample photo sets with their ground truth"};
  std::filesystem::path out;
  std::string only;
  app.add_option("OUT", out, "Folder to write the photo sets into")->required();
  app.add_option("--only", only, "Render only the set with this id");
  std::string catalogue = "samples";
  app.add_option("--catalogue",
                 catalogue,
                 "samples (the shipped sets), lamp (24 desk-lamp photographs: touching "
                 "shadows, stones light to dark, paper, grey card and felt) or hard (6 neutral "
                 "stones meeting their shadow, on grey card, paper and felt)")
      ->check(CLI::IsMember({"samples", "lamp", "hard"}));
  CLI11_PARSE(app, argc, argv);
  try {
    const std::vector<Sample> samples = catalogue == "lamp"   ? pebbledem::vision::LampCatalogue()
                                        : catalogue == "hard" ? pebbledem::vision::HardCatalogue()
                                                              : Catalogue();
    for (const Sample& s : samples) {
      if (!only.empty() && s.id != only) continue;
      const auto truth =
          pebbledem::vision::WriteSyntheticPhotoSet(s.id, s.solid, s.photo, out / s.id);
      std::printf("%s\n",
                  fmt::format("{}: {:.2f} x {:.2f} x {:.2f} mm, {:.0f} mm3",
                              s.id,
                              truth.length_mm,
                              truth.width_mm,
                              truth.height_mm,
                              truth.volume_mm3)
                      .c_str());
    }
  } catch (const pebbledem::Error& e) {
    std::fprintf(stderr, "render_photosets: %s\n", e.what());
    return 1;
  }
  return 0;
}
