#include "pebbledem/solver/compression_test.h"

// The compression test's public API and its stage loop, the scene and its walls; each stage's
// work is in the file named in compression_driver.h.

#include "compression_driver.h"

namespace pebbledem::solver {

std::string StrainLabel(double strain_percent) {
  return fmt::format("{:.2f}", strain_percent);
}

// The pebbles' mean volume-equivalent diameter: over the templates (uniform draw), or the
// mass-weighted mean of the size table's classes.
double CompressionTest::Impl::MeanDiameter() const {
  double d = 0.0;
  if (options.draw == DrawMode::kTable) {
    for (std::size_t i = 0; i < options.size_diameters_mm.size(); ++i) {
      d += 1e-3 * options.size_diameters_mm[i] * options.size_mass_fractions[i];
    }
    return options.size_ratio * d;
  }
  for (const auto& t : library->clumps) d += EquivalentDiameter(t);
  return options.size_ratio * d / static_cast<double>(library->clumps.size());
}

SceneOptions CompressionTest::Impl::MakeSceneOptions() const {
  SceneOptions s;
  s.density_kg_m3 = options.density_kg_m3;
  s.contact.kn_N_per_m = options.kn_N_per_m;
  s.contact.ks_N_per_m = options.ks_N_per_m;
  s.contact.friction = options.deposition_friction;  // the test's from the last settle
  s.local_damping = options.local_damping;
  s.time_step_fraction = options.time_step_fraction;
  s.skin_fraction = options.skin_fraction;
  s.failure_state_path = run / "unstable_state.csv";
  return s;
}

// The law between pebbles and the container or the plate, at the test's stiffness.
ContactProperties CompressionTest::Impl::WallContact() const {
  ContactProperties wall;
  wall.kn_N_per_m = options.kn_N_per_m;
  wall.ks_N_per_m = options.ks_N_per_m;
  wall.friction = options.wall_friction;
  return wall;
}

void CompressionTest::Impl::BuildEmptyScene() {
  scene = Scene(MakeSceneOptions());
  for (const auto& t : library->clumps) scene.AddTemplate(t);
  ContactProperties wall = WallContact();
  wall.friction = options.deposition_wall_friction;
  const double L = options.container_length_m, W = options.container_width_m;
  scene.AddPlane({0, 0, 0}, {0, 0, 1}, wall);
  scene.AddPlane({0, 0, 0}, {1, 0, 0}, wall);
  scene.AddPlane({L, 0, 0}, {-1, 0, 0}, wall);
  scene.AddPlane({0, 0, 0}, {0, 1, 0}, wall);
  scene.AddPlane({0, W, 0}, {0, -1, 0}, wall);
  scene.ScaleStiffness(options.deposition_stiffness_factor);
  rng.seed(options.seed);
}

double CompressionTest::Impl::HighestSphereTop() const {
  double top = 0.0;
  for (const auto& s : scene.SpherePositions()) top = std::max(top, s.z() + s.w());
  return top;
}

std::vector<double> CompressionTest::Impl::ClumpTops() const {
  const std::vector<Eigen::Vector4d> spheres = scene.SpherePositions();  // in clump order
  std::vector<double> tops;
  tops.reserve(static_cast<std::size_t>(scene.num_clumps()));
  std::size_t first = 0;
  for (int c = 0; c < scene.num_clumps(); ++c) {
    const auto count = static_cast<std::size_t>(scene.clump_sphere_count(c));
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t k = first; k < first + count; ++k) {
      top = std::max(top, spheres[k].z() + spheres[k].w());
    }
    tops.push_back(top);
    first += count;
  }
  return tops;
}

double CompressionTest::Impl::OverburdenPressure() const {
  return options.density_kg_m3 * 0.6 * 9.81 * options.layer_thickness_m;
}

void CompressionTest::Impl::EndStage(Stage next) {
  stage = next;
  stage_start_time_s = scene.time_s();
  if (next != Stage::kDone) WriteCheckpoint();
}

CompressionTest::CompressionTest(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CompressionTest::~CompressionTest() = default;
CompressionTest::CompressionTest(CompressionTest&&) noexcept = default;
CompressionTest& CompressionTest::operator=(CompressionTest&&) noexcept = default;

CompressionTest::CompressionTest(const CompressionTestOptions& options,
                                 const clump::Library& library,
                                 fs::path run_folder,
                                 CompressionTestHooks hooks)
    : impl_(std::make_unique<Impl>()) {
  if (library.clumps.empty()) {
    throw Error::BadFile(library.folder.string(), "holds no readable clump template");
  }
  Impl& m = *impl_;
  m.options = options;
  m.library = &library;
  m.run = std::move(run_folder);
  m.hooks = std::move(hooks);
  fs::create_directories(m.run);
  m.BuildEmptyScene();
  // The target porosity's volume of pebbles, or the layer's at the guess, overfilled.
  m.target_volume_m3 = m.options.target_porosity > 0.0
                           ? m.BulkVolume() * (1.0 - m.options.target_porosity)
                           : m.options.deposition_overfill * m.BulkVolume() *
                                 (1.0 - m.options.deposition_porosity_guess);
}

CompressionTest CompressionTest::Resume(const CompressionTestOptions& options,
                                        const clump::Library& library,
                                        fs::path run_folder,
                                        CompressionTestHooks hooks) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->library = &library;
  impl->run = std::move(run_folder);
  impl->hooks = std::move(hooks);
  impl->ReadCheckpoint();
  impl->resumed = true;
  return CompressionTest(std::move(impl));
}

CompressionTest CompressionTest::FromSpecimen(const CompressionTestOptions& options,
                                              const clump::Library& library,
                                              const fs::path& specimen_folder,
                                              fs::path run_folder,
                                              CompressionTestHooks hooks) {
  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  m.options = options;
  m.library = &library;
  m.run = std::move(run_folder);
  m.hooks = std::move(hooks);
  m.ReadRestartFiles(specimen_folder,
                     specimen_folder,
                     "holds no saved specimen (driver.json): expected a run's specimen/ folder, "
                     "written once its bed is made",
                     /*whole=*/false);
  if (m.stage != Stage::kSettleStiff) {
    throw Error::BadField((specimen_folder / "driver.json").string(),
                          "stage",
                          "expected a specimen saved before its test");
  }
  // This test's friction, then its last settle, as the run that made the specimen did.
  m.scene.SetFriction(m.options.friction, m.options.wall_friction);
  m.specimen_source = fs::absolute(specimen_folder).lexically_normal();
  fs::create_directories(m.run);
  m.SaveSpecimen();  // the run's own copy: a run pressed from it is pressed from the same bits
  m.WriteCheckpoint();
  return CompressionTest(std::move(impl));
}

fs::path CompressionTest::SpecimenFolder(const fs::path& run_folder) {
  return run_folder / "specimen";
}

bool CompressionTest::SameSpecimen(const CompressionTestOptions& a,
                                   const CompressionTestOptions& b) {
  return Impl::SpecimenFingerprint(a) == Impl::SpecimenFingerprint(b);
}

bool CompressionTest::HasCheckpoint(const fs::path& run_folder) {
  return fs::exists(run_folder / "checkpoint" / "driver.json") ||
         fs::exists(run_folder / "checkpoint.old" / "driver.json");
}

void CompressionTest::SetInvocation(RunInvocation invocation) {
  impl_->invocation = std::move(invocation);
}

CompressionTestSummary CompressionTest::Run() {
  Impl& m = *impl_;
  // A new run's restart files before its first step: a run stopped at any step, even before
  // its first stage ends, resumes (from the start) and gives the bits of one never stopped.
  if (m.scene.step_count() == 0 && m.stage == Stage::kRain && m.scene.num_clumps() == 0) {
    m.WriteCheckpoint();
  }
  while (m.stage != Stage::kDone) {
    const auto start = std::chrono::steady_clock::now();
    const StepStatistics before = m.scene.statistics();
    const Stage stage = m.stage;
    switch (stage) {
      case Stage::kRain:
        if (m.dt_soft == 0.0 && m.scene.num_clumps() == 0) {
          m.InsertBatch();
          m.dt_soft = m.options.time_step_fraction * m.scene.CriticalTimeStep();
          m.scene.SetTimeStep(m.dt_soft);
        }
        m.RunRain();
        break;
      case Stage::kSettleSoft:
        m.RunSettle(Stage::kLevel);
        break;
      case Stage::kLevel:
        m.RunLevel();
        break;
      case Stage::kLidDown:
        m.RunLidDown();
        break;
      case Stage::kSettleLid:
        m.RunSettle(Stage::kSettleLevelled);
        break;
      case Stage::kSettleLevelled:
        m.RunSettle(Stage::kStiffen);
        break;
      case Stage::kStiffen:
        m.RunStiffen();
        break;
      case Stage::kSettleStiff:
        m.RunSettle(Stage::kCompress);
        break;
      case Stage::kCompress:
        m.RunCompression();
        break;
      case Stage::kDone:
        break;
    }
    const std::string name(StageName(stage));
    StageEntry(m.timings, name) += SecondsSince(start);
    AddStageStatistics(StageEntry(m.stage_statistics, name), before, m.scene.statistics());
  }
  const CompressionTestSummary summary = m.Summary();
  WriteTextAtomically(m.run / "specimen.json", ToJson(summary.specimen).dump(2) + "\n");
  WriteRunMetadata(m.run / "metadata.json", m.Metadata(summary));
  return summary;
}

}  // namespace pebbledem::solver
