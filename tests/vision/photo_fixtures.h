#pragma once
// The vision suites' small rendered photo sets: the conditions and the solid the edge-stage,
// batch and renderer tests share (a 480 x 360 photograph at 0.16 mm per pixel keeps each set
// under a second to render and process; the shipped samples are 960 x 720 at 0.08).

#include "pebbledem/vision/synthetic_photo.h"

namespace pebbledem::vision {

// The renderer's paper backdrop and shadow, at the small size.
inline PhotoConditions SmallPhoto() {
  PhotoConditions p;
  p.width_px = 480;
  p.height_px = 360;
  p.mm_per_pixel = 0.16;
  return p;
}

// The same as a greyscale PNG, as the batch tests write them (no JPEG noise, no colour step).
inline PhotoConditions SmallGreyPhoto() {
  PhotoConditions p = SmallPhoto();
  p.jpeg = false;
  p.color = false;
  return p;
}

// A pebble-sized ellipsoid (38 x 27 x 17 mm).
inline SyntheticSolid SmallSolid() {
  SyntheticSolid s;
  s.length_mm = 38;
  s.width_mm = 27;
  s.height_mm = 17;
  return s;
}

}  // namespace pebbledem::vision
