// Restart files: the driver's state, the fingerprints of the library and the configuration,
// and checkpoint folders replaced by renames.

#include <zlib.h>

#include <limits>
#include <optional>

#include "compression_driver.h"

namespace pebbledem::solver {
namespace {

// CRC-32 (zlib's) of a byte range, as 8 hex digits.
std::string Crc32(const void* data, std::size_t bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* p = static_cast<const Bytef*>(data);
  while (bytes > 0) {  // zlib takes at most a uInt at a time
    const auto n = static_cast<uInt>(std::min<std::size_t>(bytes, 1u << 30));
    crc = crc32(crc, p, n);
    p += n;
    bytes -= n;
  }
  return fmt::format("{:08x}", crc);
}

// An integer field of driver.json: a JSON integer within [lo, hi]. nlohmann converts a float,
// even -5e104, to an integer by a cast whose overflow is undefined behaviour.
template <typename T>
T IntegerField(const json& j, const fs::path& file, const char* key, T lo, T hi) {
  const json& v = j.at(key);
  std::optional<std::int64_t> value;  // every range here lies within int64's
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      value = static_cast<std::int64_t>(u);
    }
  } else if (v.is_number_integer()) {
    value = v.get<std::int64_t>();
  }
  if (value && *value >= static_cast<std::int64_t>(lo) && *value <= static_cast<std::int64_t>(hi)) {
    return static_cast<T>(*value);
  }
  throw Error::BadField(
      file.string(), key, fmt::format("{}: expected an integer in [{}, {}]", v.dump(), lo, hi));
}

// A number field of driver.json: a finite JSON number within [lo, hi] (a damaged one, 1e300 or
// -1 where a volume belongs, used to rain for ever or fail later naming no file).
double NumberField(const json& j, const fs::path& file, const char* key, double lo, double hi) {
  const json& v = j.at(key);
  if (v.is_number()) {
    const double x = v.get<double>();
    if (std::isfinite(x) && x >= lo && x <= hi) return x;
  }
  throw Error::BadField(
      file.string(), key, fmt::format("{}: expected a number in [{}, {}]", v.dump(), lo, hi));
}

std::string FileCrc32(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error::BadFile(file.string(), "cannot be read");
  std::vector<char> bytes(static_cast<std::size_t>(fs::file_size(file)));
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (in.gcount() != static_cast<std::streamsize>(bytes.size())) {
    throw Error::BadFile(file.string(), "could not be read whole");
  }
  return Crc32(bytes.data(), bytes.size());
}

// The values of the fields of one role, in VisitFields' order (enums as their numbers).
json FieldValues(const CompressionTestOptions& o, FieldRole role) {
  json values = json::array();
  VisitFields(o, [&](std::string_view, const auto& v, FieldRole r) {
    using T = std::decay_t<decltype(v)>;
    if (r != role) return;
    if constexpr (std::is_enum_v<T>) {
      values.push_back(static_cast<int>(v));
    } else if constexpr (std::is_same_v<T, fs::path>) {
      values.push_back(v.string());
    } else {
      values.push_back(v);
    }
  });
  return values;
}

// The fields of one role whose values differ between two of FieldValues' arrays, by name
// (those past the shorter array's end too: a checkpoint of a version with fewer fields).
std::string DifferingFields(const json& a, const json& b, FieldRole role) {
  std::vector<std::string> names;
  const CompressionTestOptions defaults;
  VisitFields(defaults, [&](std::string_view name, const auto&, FieldRole r) {
    if (r == role) names.emplace_back(name);
  });
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const bool same = a.is_array() && b.is_array() && i < a.size() && i < b.size() && a[i] == b[i];
    if (!same) out += (out.empty() ? "" : ", ") + names[i];
  }
  return out;
}

// The same for two options fingerprints, [the specimen's fields, then the test's].
std::string DifferingOptions(const json& saved, const json& now) {
  const bool whole = saved.is_array() && !saved.empty();
  const json saved_test =
      whole ? json(std::vector<json>(saved.begin() + 1, saved.end())) : json::array();
  const json now_test = json(std::vector<json>(now.begin() + 1, now.end()));
  std::string fields = DifferingFields(whole ? saved[0] : json(), now[0], FieldRole::kSpecimen);
  const std::string test = DifferingFields(saved_test, now_test, FieldRole::kTest);
  if (!test.empty()) fields += (fields.empty() ? "" : ", ") + test;
  return fields;
}

}  // namespace

json CompressionTest::Impl::DriverState() const {
  std::ostringstream rng_state;
  rng_state << rng;
  json j;
  j["format_version"] = kDriverFormatVersion;
  j["library"] = LibraryFingerprint();
  j["options"] = OptionsFingerprint();
  j["specimen_options"] = SpecimenFingerprint(options);
  j["specimen_source"] = specimen_source.string();
  j["stage"] = static_cast<int>(stage);
  j["rng"] = rng_state.str();
  j["target_volume_m3"] = target_volume_m3;
  j["rained_volume_m3"] = rained_volume_m3;
  j["round"] = round;
  j["levelled_surface_m"] = levelled_surface_m;
  j["batch_start_time_s"] = batch_start_time_s;
  j["batch_bottom_m"] = batch_bottom_m;
  j["batch_in_air"] = batch_in_air;
  j["pending_template"] = pending_template;
  j["pending_scale"] = pending_scale;
  j["stage_start_time_s"] = stage_start_time_s;
  j["lid"] = lid;
  j["lid_steps_left"] = lid_steps_left;
  j["lid_velocity_m_s"] = lid_velocity_m_s;
  j["lid_wait_chunks"] = lid_wait_chunks;
  j["lid_peak_pressure_Pa"] = lid_peak_pressure_Pa;
  j["making_friction_scale"] = making_friction_scale;
  j["lid_stall_chunks"] = lid_stall_chunks;
  j["plate_pebbles"] = plate_pebbles;
  j["floor_share_max"] = floor_share_max;
  j["floor_share_strain_percent"] = floor_share_strain_percent;
  j["test_max_overlap_fraction"] = test_max_overlap_fraction;
  j["first_contact_penetration_m"] = first_contact_penetration_m;
  j["floor_force_at_rest"] = floor_force_at_rest;
  j["plate"] = plate;
  j["plate_start_z_m"] = plate_start_z_m;
  j["compress_start_step"] = compress_start_step;
  j["compress_steps"] = compress_steps;
  j["record_steps"] = record_steps;
  j["next_checkpoint"] = next_checkpoint;
  j["penetration_m"] = penetration_m;
  j["plate_velocity_m_s"] = plate_velocity_m_s;
  // Row by row (gcc 12 warns of a null dereference inside nlohmann's array-of-arrays path).
  json rows_json = json::array();
  for (const auto& r : rows) {
    json row = json::array();
    for (double x : r) row.push_back(x);
    rows_json.push_back(std::move(row));
  }
  j["rows"] = std::move(rows_json);
  json t = json::array();
  for (const auto& s : table) t.push_back(ToJson(s));
  j["table"] = t;
  j["specimen"] = ToJson(specimen);
  j["dt_soft"] = dt_soft;
  j["dt_test"] = dt_test;
  j["warnings"] = warnings;
  return j;
}

void CompressionTest::Impl::LoadDriverState(const json& j, const fs::path& file, bool whole) {
  if (j.value("format_version", 0) != kDriverFormatVersion) {
    throw Error::BadField(
        file.string(), "format_version", fmt::format("expected {}", kDriverFormatVersion));
  }
  if (j.at("library") != LibraryFingerprint()) {
    throw Error::BadField(file.string(),
                          "library",
                          "the checkpoint was written for another clump library (templates "
                          "differ); resume with the library the run started with");
  }
  if (whole && j.at("options") != OptionsFingerprint()) {
    const std::string fields = DifferingOptions(j.at("options"), OptionsFingerprint());
    throw Error::BadField(
        file.string(),
        "options",
        fmt::format("the checkpoint was written with another configuration than the run "
                    "folder's config.toml (edited since, written by another version, or "
                    "driver.json damaged; fields that differ: {}); put the run's configuration "
                    "back, or start the run again (--force)",
                    fields));
  }
  if (!whole && j.at("specimen_options") != SpecimenFingerprint(options)) {
    throw Error::BadField(
        file.string(),
        "specimen_options",
        fmt::format(
            "the specimen was made by another configuration (fields that differ: {}; "
            "the deposition's friction follows material.friction unless "
            "deposition.friction is given); press it with a configuration that differs "
            "only in the plate, the friction, the compression's records or the verdict",
            DifferingFields(
                j.at("specimen_options"), SpecimenFingerprint(options), FieldRole::kSpecimen)));
  }
  const int stage_number =
      IntegerField<int>(j, file, "stage", 0, static_cast<int>(Stage::kDone));  // a stage number
  stage = static_cast<Stage>(stage_number);
  specimen_source = j.at("specimen_source").get<std::string>();
  std::istringstream rng_state(j.at("rng").get<std::string>());
  rng_state >> rng;
  // A round rains at most a box of solid; all rounds, at most deposition.max_rounds boxes.
  const double box =
      options.container_length_m * options.container_width_m * options.container_height_m;
  const double all_rounds = options.deposition_max_rounds * box;
  constexpr double kFar = 1e12;  // a time, a height, a speed: finite is what can be checked
  target_volume_m3 = NumberField(j, file, "target_volume_m3", 0.0, all_rounds);
  rained_volume_m3 = NumberField(j, file, "rained_volume_m3", 0.0, all_rounds);
  if (target_volume_m3 - rained_volume_m3 > box) {
    throw Error::BadField(file.string(),
                          "target_volume_m3",
                          fmt::format("{} m3 with {} m3 rained: expected at most the box's {} m3 "
                                      "more",
                                      target_volume_m3,
                                      rained_volume_m3,
                                      box));
  }
  constexpr std::int64_t kMost = std::int64_t{1} << 53;  // a double's integers
  round = IntegerField<int>(j, file, "round", 0, 100);
  levelled_surface_m = j.value("levelled_surface_m", -1.0);  // absent before it was kept
  batch_start_time_s = NumberField(j, file, "batch_start_time_s", 0.0, kFar);
  batch_bottom_m = NumberField(j, file, "batch_bottom_m", -kFar, kFar);
  batch_in_air = j.at("batch_in_air");
  pending_template = IntegerField<int>(
      j, file, "pending_template", -1, static_cast<int>(library->clumps.size()) - 1);
  pending_scale = NumberField(j, file, "pending_scale", 0.0, kFar);
  stage_start_time_s = NumberField(j, file, "stage_start_time_s", 0.0, kFar);
  lid = IntegerField<int>(j, file, "lid", -1, 1000);
  lid_steps_left = IntegerField<std::int64_t>(j, file, "lid_steps_left", 0, kMost);
  lid_velocity_m_s = NumberField(j, file, "lid_velocity_m_s", -kFar, kFar);
  lid_wait_chunks = IntegerField<std::int64_t>(j, file, "lid_wait_chunks", 0, kMost);
  lid_peak_pressure_Pa = NumberField(j, file, "lid_peak_pressure_Pa", 0.0, kFar);
  // Absent in restart files from before specimen.target_porosity (which lowered nothing).
  making_friction_scale = j.contains("making_friction_scale")
                              ? NumberField(j, file, "making_friction_scale", 0.0, 1.0)
                              : 1.0;
  lid_stall_chunks = j.contains("lid_stall_chunks")
                         ? IntegerField<std::int64_t>(j, file, "lid_stall_chunks", 0, kMost)
                         : 0;
  plate_pebbles = IntegerField<int>(j, file, "plate_pebbles", -1, 1 << 30);
  floor_share_max = NumberField(j, file, "floor_share_max", 0.0, kFar);
  floor_share_strain_percent = NumberField(j, file, "floor_share_strain_percent", -kFar, kFar);
  test_max_overlap_fraction = NumberField(j, file, "test_max_overlap_fraction", 0.0, kFar);
  first_contact_penetration_m =
      NumberField(j, file, "first_contact_penetration_m", -1.0, kFar);  // -1: none yet
  floor_force_at_rest = j.at("floor_force_at_rest").get<std::vector<double>>();
  plate = IntegerField<int>(j, file, "plate", -1, 1000);
  plate_start_z_m = NumberField(j, file, "plate_start_z_m", -kFar, kFar);
  compress_start_step = IntegerField<std::int64_t>(j, file, "compress_start_step", 0, kMost);
  compress_steps = IntegerField<std::int64_t>(j, file, "compress_steps", 0, kMost);
  record_steps = IntegerField<std::int64_t>(j, file, "record_steps", 1, kMost);
  next_checkpoint =
      IntegerField<std::size_t>(j, file, "next_checkpoint", 0, options.checkpoints_percent.size());
  penetration_m = NumberField(j, file, "penetration_m", -kFar, kFar);
  plate_velocity_m_s = NumberField(j, file, "plate_velocity_m_s", -kFar, kFar);
  rows = j.at("rows").get<std::vector<CurveRow>>();
  table.clear();
  for (const auto& t : j.at("table")) table.push_back(ContactForceSummaryFromJson(t));
  specimen = SpecimenFromJson(j.at("specimen"));
  dt_soft = NumberField(j, file, "dt_soft", 0.0, kFar);
  dt_test = NumberField(j, file, "dt_test", 0.0, kFar);
  warnings = j.at("warnings").get<std::vector<std::string>>();
}

json CompressionTest::Impl::LibraryFingerprint() const {
  json ids = json::array();
  for (const auto& t : library->clumps) {
    // The spheres' and mass properties' bytes too: a template whose spheres moved, with the same
    // id, count and volume, is another library.
    std::vector<double> values;
    for (const auto& sphere : t.spheres) {
      values.insert(values.end(),
                    {sphere.center.x(), sphere.center.y(), sphere.center.z(), sphere.radius});
    }
    values.insert(values.end(),
                  {t.inertia_over_density_m5.x(),
                   t.inertia_over_density_m5.y(),
                   t.inertia_over_density_m5.z()});
    ids.push_back({t.id,
                   t.spheres.size(),
                   t.volume_m3,
                   Crc32(values.data(), values.size() * sizeof(double))});
  }
  return ids;
}

json CompressionTest::Impl::SpecimenFingerprint(const CompressionTestOptions& o) {
  return FieldValues(o, FieldRole::kSpecimen);
}

json CompressionTest::Impl::OptionsFingerprint() const {
  // Everything that decides the physics: the specimen's making, then the test (VisitFields).
  json j = json::array({SpecimenFingerprint(options)});
  for (auto& v : FieldValues(options, FieldRole::kTest)) j.push_back(std::move(v));
  return j;
}

// Scene and driver state go into a new folder that replaces the old one by renames, so a kill
// at any moment leaves one complete checkpoint (checkpoint/ or, between the renames,
// checkpoint.old/).
void CompressionTest::Impl::WriteRestartFiles(const fs::path& dir) const {
  fs::path fresh = dir, old = dir;
  fresh += ".new";
  old += ".old";
  fs::remove_all(fresh);
  fs::create_directories(fresh);
  scene.WriteCheckpoint(fresh / "scene.bin");
  json driver = DriverState();
  driver["scene_bin_crc32"] = FileCrc32(fresh / "scene.bin");
  WriteTextAtomically(fresh / "driver.json", driver.dump(1));
  fs::remove_all(old);
  if (fs::exists(dir)) fs::rename(dir, old);
  fs::rename(fresh, dir);
  fs::remove_all(old);
}

void CompressionTest::Impl::ReadRestartFiles(const fs::path& dir,
                                             const fs::path& named,
                                             std::string_view missing,
                                             bool whole) {
  const fs::path driver = dir / "driver.json";
  std::ifstream in(driver);
  if (!in) throw Error::BadFile(named.string(), missing);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw Error::BadFile(driver.string(), fmt::format("not valid JSON: {}", e.what()));
  }
  try {
    LoadDriverState(j, driver, whole);
  } catch (const json::exception& e) {
    // A field missing or of another type: nlohmann's message names it, not the file; its
    // words are kept, after its "[json.exception.out_of_range.403] " tag.
    const std::string what = e.what();
    const std::size_t tag = what.find("] ");
    throw Error::BadFile(
        driver.string(),
        fmt::format("damaged: {} (a field missing or of another type); start the run again "
                    "(--force)",
                    tag == std::string::npos ? what : what.substr(tag + 2)));
  }
  // The scene's bytes as they were written (a same-size corruption reads without complaint).
  const fs::path scene_file = dir / "scene.bin";
  if (fs::exists(scene_file)) {
    const std::string crc = FileCrc32(scene_file);
    const auto recorded = j.find("scene_bin_crc32");
    if (recorded == j.end() || !recorded->is_string()) {
      throw Error::BadField(driver.string(),
                            "scene_bin_crc32",
                            "missing: expected scene.bin's CRC-32 as 8 hex digits; the file is "
                            "damaged; start the run again (--force)");
    }
    if (recorded->get<std::string>() != crc) {
      throw Error::BadFile(
          scene_file.string(),
          fmt::format("its CRC-32 is {}, not the {} that driver.json recorded when it was "
                      "written: the file is damaged or not this checkpoint's; start the run "
                      "again (--force)",
                      crc,
                      recorded == j.end() ? std::string("(none)") : recorded->dump()));
    }
  }
  scene = Scene::ReadCheckpoint(scene_file, MakeSceneOptions());
  // What driver.json says of the scene, against the scene: its walls, its clumps.
  const auto wall_index = [&](const char* key, int index) {
    if (index >= scene.num_walls()) {
      throw Error::BadField(
          driver.string(),
          key,
          fmt::format("{}: expected a wall of scene.bin's {} (or -1)", index, scene.num_walls()));
    }
  };
  wall_index("lid", lid);
  wall_index("plate", plate);
  if (!floor_force_at_rest.empty() &&
      floor_force_at_rest.size() != static_cast<std::size_t>(scene.num_clumps())) {
    throw Error::BadField(driver.string(),
                          "floor_force_at_rest",
                          fmt::format("{} values: expected one per clump of scene.bin ({})",
                                      floor_force_at_rest.size(),
                                      scene.num_clumps()));
  }
}

void CompressionTest::Impl::SaveSpecimen() const {
  WriteRestartFiles(SpecimenFolder(run));
}

void CompressionTest::Impl::WriteCheckpoint() {
  WriteRestartFiles(CheckpointDir());
  last_checkpoint_wall = std::chrono::steady_clock::now();
  last_checkpoint_step = scene.step_count();
}

void CompressionTest::Impl::MaybeCheckpoint() {
  const bool by_steps = options.checkpoint_every_steps > 0 &&
                        scene.step_count() - last_checkpoint_step >= options.checkpoint_every_steps;
  if (by_steps || SecondsSince(last_checkpoint_wall) >= options.checkpoint_interval_s) {
    WriteCheckpoint();
  }
}

void CompressionTest::Impl::ReadCheckpoint() {
  fs::path dir = CheckpointDir();
  if (!fs::exists(dir / "driver.json") && fs::exists(run / "checkpoint.old" / "driver.json")) {
    dir = run / "checkpoint.old";
  }
  ReadRestartFiles(
      dir, run, "holds no restart files (checkpoint/driver.json): nothing to resume", true);
  last_checkpoint_step = scene.step_count();
}

}  // namespace pebbledem::solver
