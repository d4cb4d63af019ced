// Model files: the committed models load with their declared parts; writing and reading round-trip;
// malformed model files are rejected with messages naming file, line and key.
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/gripper.hpp"
#include "binpick/core/model_io.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>
#include <fstream>

namespace binpick {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const fs::path kModels = fs::path(BINPICK_SOURCE_DIR) / "models";
const fs::path kData = fs::path(BINPICK_TEST_DATA) / "models";

template <class F>
std::string model_io_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError thrown)";
}

fs::path model_io_temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("binpick_test_model_io_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(ModelIo, BlockModelFile) {
  const ObjectModel m = load_model(kModels / "block" / "block.yaml");
  EXPECT_EQ(m.name, "block");
  ASSERT_EQ(m.planes.size(), 11u);
  int ignored = 0;
  for (const auto& p : m.planes)
    if (p.ignore) {
      ++ignored;
      EXPECT_NEAR(p.normal_O.z(), -1.0, 1e-9) << "only the base plane is ignored";
    }
  EXPECT_EQ(ignored, 1);
  EXPECT_EQ(usable_feature_count(m), 10);
  EXPECT_EQ(m.pairs.size(), 90u);
  // The hand-written grasp first, then the synthesized ones, best first.
  ASSERT_GE(m.grasps.size(), 5u);
  EXPECT_NEAR(m.grasps[0].jaw_opening, 0.055, 1e-12);
  EXPECT_FALSE(m.grasps[0].quality);
  for (std::size_t i = 1; i < m.grasps.size(); ++i) {
    ASSERT_TRUE(m.grasps[i].quality);
    if (i > 1) {
      EXPECT_GE(m.grasps[i - 1].quality->score, m.grasps[i].quality->score);
    }
  }
  ASSERT_EQ(m.convex_parts.size(), 1u);
  EXPECT_NEAR(m.mass, 7200.0 * m.mesh.volume(), 1e-9);
  std::string why;
  EXPECT_TRUE(usable_as_dynamic_body(m, &why)) << why;
  EXPECT_EQ(m.source, kModels / "block" / "block.yaml");
}

TEST(ModelIo, CastingModelFile) {
  const ObjectModel m = load_model(kModels / "casting" / "casting.yaml");
  EXPECT_EQ(m.planes.size(), 13u);
  ASSERT_EQ(m.cylinders.size(), 1u);
  EXPECT_NEAR(std::abs(m.cylinders[0].axis_O.x()), 1.0, 1e-6);
  EXPECT_NEAR(m.cylinders[0].radius, 0.020, 2e-4);
  EXPECT_NEAR(m.cylinders[0].half_length, 0.035, 1e-6);
  EXPECT_EQ(usable_feature_count(m), 14);
  EXPECT_EQ(m.pairs.size(), 14u * 13u);
  // The paper's grasp first (§8), then the synthesized ones, best first.
  ASSERT_GE(m.grasps.size(), 5u);
  for (std::size_t i = 1; i < m.grasps.size(); ++i) {
    ASSERT_TRUE(m.grasps[i].quality);
    if (i > 1) {
      EXPECT_GE(m.grasps[i - 1].quality->score, m.grasps[i].quality->score);
    }
  }
  const GraspPoint& g = m.grasps[0];
  EXPECT_FALSE(g.quality) << "written by hand";
  // The contacts are the centres of the cylinder's end faces, which are model planes.
  for (const Eigen::Vector3d& c : {g.contact_a_O, g.contact_b_O}) {
    bool on_end_face = false;
    for (const auto& p : m.planes)
      on_end_face |= std::abs(std::abs(p.normal_O.x()) - 1.0) < 1e-9 && std::abs(p.normal_O.dot(c) - p.offset) < 1e-6;
    EXPECT_TRUE(on_end_face);
    EXPECT_NEAR((c - m.cylinders[0].center_O).cross(m.cylinders[0].axis_O).norm(), 0.0, 1e-4) << "on the axis";
  }
  EXPECT_NEAR(g.jaw_opening, 0.080, 1e-12);
  EXPECT_LT(g.jaw_opening, GripperModel{}.max_opening);
  EXPECT_EQ(m.convex_parts.size(), 3u);
  EXPECT_GT(m.mass, 1.0);
  EXPECT_LT(m.mass, 2.0);
}

TEST(ModelIo, WriteThenLoadRoundTrips) {
  const fs::path dir = model_io_temp_dir("roundtrip");
  fs::copy_file(kModels / "casting" / "casting.stl", dir / "casting.stl");
  for (int i = 0; i < 3; ++i)
    fs::copy_file(kModels / "casting" / ("casting_part" + std::to_string(i) + ".stl"),
                  dir / ("casting_part" + std::to_string(i) + ".stl"));
  const ModelFileSpec spec = read_model_spec(kModels / "casting" / "casting.yaml");
  const ObjectModel a = build_model(spec, dir, (dir / "casting.yaml").string());
  write_model_file(a, spec, dir / "casting.yaml");
  const ObjectModel b = load_model(dir / "casting.yaml");
  ASSERT_EQ(a.planes.size(), b.planes.size());
  for (std::size_t i = 0; i < a.planes.size(); ++i) EXPECT_EQ(a.planes[i].normal_O, b.planes[i].normal_O);
  EXPECT_EQ(a.pairs.size(), b.pairs.size());
  EXPECT_EQ(read_text_file(dir / "casting.yaml"), read_text_file(kModels / "casting" / "casting.yaml"));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos);
}

TEST(ModelIo, SynthesizedGraspFieldsRoundTrip) {
  const fs::path dir = model_io_temp_dir("grasps");
  ModelFileSpec spec = spec_for_mesh(kModels / "block" / "block.stl", dir / "block.yaml");
  GraspPoint g;
  g.contact_a_O = Eigen::Vector3d(0, -0.0225, -0.004);
  g.contact_b_O = Eigen::Vector3d(0, 0.0225, -0.004);
  g.approach_O = Eigen::Vector3d(0, 0, -1);
  g.approach_range = 1.25;
  g.jaw_opening = 0.055;
  g.quality = GraspQuality{0.875, 0.0041, 0.93, 0.43};
  spec.grasps = {g};
  const ObjectModel m = build_model(spec, dir, (dir / "block.yaml").string());
  write_model_file(m, spec, dir / "block.yaml");
  const ObjectModel back = load_model(dir / "block.yaml");
  ASSERT_EQ(back.grasps.size(), 1u);
  const GraspPoint& r = back.grasps[0];
  EXPECT_EQ(r.approach_O, g.approach_O);
  EXPECT_EQ(r.approach_range, 1.25);
  ASSERT_TRUE(r.quality);
  EXPECT_EQ(r.quality->score, 0.875);
  EXPECT_EQ(r.quality->com_offset, 0.0041);
  EXPECT_EQ(r.quality->contact, 0.93);
  EXPECT_EQ(r.quality->cone_margin, 0.43);
  EXPECT_THAT(read_text_file(dir / "block.yaml"),
              HasSubstr("approach_range: 1.25\n    jaw_opening: 0.055\n    quality: {score: 0.875, com_offset: 0.0041, "
                        "contact: 0.93, cone_margin: 0.43}"));
}

TEST(ModelIo, BareMeshSpecWritesALoadableModel) {
  const fs::path dir = model_io_temp_dir("bare");
  const ModelFileSpec spec = spec_for_mesh(kModels / "block" / "block.stl", dir / "block.yaml", 1.0, 2700.0);
  const ObjectModel m = build_model(spec, dir, (dir / "block.yaml").string());
  write_model_file(m, spec, dir / "block.yaml");
  const ObjectModel back = load_model(dir / "block.yaml");
  EXPECT_EQ(back.planes.size(), 11u);
  EXPECT_EQ(usable_feature_count(back), 11) << "nothing ignored without an override";
  EXPECT_NEAR(back.mass, 2700.0 * back.mesh.volume(), 1e-9);
}

TEST(ModelIo, ExtractionTolerancesAreDeclaredWrittenAndApplied) {
  const fs::path dir = model_io_temp_dir("extraction");
  save_stl(make_prism_mesh({{-0.020, -0.005},
                            {0.020, -0.005},
                            {0.020, 0.005},
                            {0.0005, 0.005},
                            {0.0005, 0.004},
                            {-0.0005, 0.004},
                            {-0.0005, 0.005},
                            {-0.020, 0.005}},
                           0.015),
           dir / "grooved.stl");
  ModelFileSpec spec = spec_for_mesh(dir / "grooved.stl", dir / "grooved.yaml");
  const ObjectModel merged = build_model(spec, dir, (dir / "grooved.yaml").string());
  EXPECT_EQ(merged.planes.size(), 6u) << "the grooved top is one face";
  write_model_file(merged, spec, dir / "grooved.yaml");
  // Every tolerance is written, so a user sees what to change.
  const std::string text = read_text_file(dir / "grooved.yaml");
  EXPECT_THAT(text, HasSubstr("extraction:\n  coplanar_angle: 0.02\n  coplanar_offset: 0.0005\n  coplanar_gap: 0.003\n  "
                              "min_cylinder_radius: 0.005\n  min_cylinder_width: 0.008\n"));
  EXPECT_EQ(read_model_spec(dir / "grooved.yaml").extraction.coplanar_gap, 0.003);
  EXPECT_EQ(load_model(dir / "grooved.yaml").planes.size(), 6u);
  // A smaller gap edited into the file splits the face again: the record no longer matches.
  std::string edited = text;
  edited.replace(edited.find("coplanar_gap: 0.003"), 19, "coplanar_gap: 0.0005");
  write_atomically(dir / "grooved.yaml", [&](std::ostream& os) { os << edited; });
  EXPECT_THAT(model_io_error([&] { load_model(dir / "grooved.yaml"); }),
              HasSubstr("extracted.planes: the file records 6 but the mesh gives 7: regenerate the model file (binpick model)"));
  spec.extraction.coplanar_gap = 0.0005;
  const ObjectModel split = build_model(spec, dir, (dir / "grooved.yaml").string());
  EXPECT_EQ(split.planes.size(), 7u);
  write_model_file(split, spec, dir / "grooved.yaml");
  EXPECT_EQ(load_model(dir / "grooved.yaml").planes.size(), 7u);
}

TEST(ModelIo, OverridesAndDeclaredFeatures) {
  const fs::path dir = model_io_temp_dir("overrides");
  for (const char* f : {"casting.stl", "casting_part0.stl", "casting_part1.stl", "casting_part2.stl"})
    fs::copy_file(kModels / "casting" / f, dir / f);
  {
    std::ofstream os(dir / "casting.yaml");
    os << "name: casting_overridden\nmesh: casting.stl\nmass: 1.5\n"
          "cylinder_overrides:\n  - axis: [-1, 0, 0]\n    radius: 0.02\n"
          "plane_overrides:\n  - normal: [1, 0, 0]\n    offset: 0.035\n"
          "extra_planes:\n  - normal: [0, 0, 1]\n    offset: 0.02\n    area: 0.0001\n"
          "extra_cylinders:\n  - axis: [0, 0, 1]\n    center: [0, 0, -0.07]\n    radius: 0.005\n    half_length: 0.01\n"
          "    convex: false\n";
  }
  const ObjectModel m = load_model(dir / "casting.yaml");
  EXPECT_EQ(m.name, "casting_overridden");
  EXPECT_DOUBLE_EQ(m.mass, 1.5);
  ASSERT_EQ(m.planes.size(), 14u);
  ASSERT_EQ(m.cylinders.size(), 2u);
  EXPECT_TRUE(m.cylinders[0].ignore) << "the extracted cylinder, selected by its axis in either sense";
  EXPECT_FALSE(m.cylinders[1].convex);
  int ignored_planes = 0;
  for (const auto& p : m.planes) ignored_planes += p.ignore ? 1 : 0;
  EXPECT_EQ(ignored_planes, 1) << "only the +x end face (the -x one has offset 0.035 along -x)";
  EXPECT_EQ(usable_feature_count(m), 14 + 1 + 1 - 2);
  EXPECT_EQ(m.pairs.size(), 14u * 13u);
  EXPECT_NEAR(m.planes.back().rect_axis_v_O.dot(m.planes.back().normal_O.cross(m.planes.back().rect_axis_u_O)), 1.0, 1e-12);
}

TEST(ModelIo, DescribeListsCountsAreasAndPairTable) {
  const std::string d = describe_model(load_model(kModels / "casting" / "casting.yaml"));
  EXPECT_THAT(d, HasSubstr("planes           13"));
  EXPECT_THAT(d, HasSubstr("cylinders        1"));
  EXPECT_THAT(d, HasSubstr("pair table 182 = k(k-1)"));
  EXPECT_THAT(d, HasSubstr("covered          100.0 % of the mesh area by features"));
  EXPECT_THAT(d, HasSubstr("symmetries       1 discrete rotation (identity only)"));
  EXPECT_THAT(d, HasSubstr("boundary box     70.0 x 39.8 x 109.9 mm"));
}

TEST(ModelIo, StaleExtractedRecordIsAnError) {
  const fs::path dir = model_io_temp_dir("stale");
  fs::copy_file(kModels / "block" / "block_part0.stl", dir / "block_part0.stl");
  // A different mesh under the old name: the casting's boss is a convex 7-face solid.
  save_stl(make_casting_model().convex_parts.at(2), dir / "block.stl");
  fs::copy_file(kModels / "block" / "block.yaml", dir / "block.yaml");
  const std::string msg = model_io_error([&] { load_model(dir / "block.yaml"); });
  EXPECT_THAT(msg, StartsWith((dir / "block.yaml").string() + ":"));
  EXPECT_THAT(msg, HasSubstr("extracted.planes: the file records 11 but the mesh gives 7: regenerate the model file "
                             "(binpick model)"));
}

// ---- malformed model files ----

TEST(ModelIoBadInput, UnknownKey) {
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "unknown_key.yaml"); }),
            (kData / "unknown_key.yaml").string() +
                ":3: densty: unknown key (expected one of: convex_parts, cylinder_overrides, density, extra_cylinders, "
                "extra_planes, extracted, extraction, grasps, mass, mesh, name, plane_overrides, scale)");
}

TEST(ModelIoBadInput, ExtractionToleranceOutOfRange) {
  EXPECT_EQ(
      model_io_error([] { read_model_spec(kData / "bad_extraction.yaml"); }),
      (kData / "bad_extraction.yaml").string() + ":7: extraction.coplanar_gap: expected a number in [0, 0.05] m, got '-0.001'");
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "bad_extraction_key.yaml"); }),
            (kData / "bad_extraction_key.yaml").string() +
                ":6: extraction.coplanar_gaps: unknown key (expected one of: coplanar_angle, coplanar_gap, coplanar_offset, "
                "min_cylinder_radius, min_cylinder_width, symmetry_inlier_fraction, symmetry_max_deviation, symmetry_tol)");
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "bad_symmetry_fraction.yaml"); }),
            (kData / "bad_symmetry_fraction.yaml").string() +
                ":6: extraction.symmetry_inlier_fraction: expected a number in [0.5, 1] of the samples, got '0.4'");
}

TEST(ModelIoBadInput, WrongUnitsNameTheModelFileAndSuggestTheScale) {
  const fs::path yaml = kData / "wrong_units.yaml";
  EXPECT_EQ(model_io_error([&] { load_model(yaml); }),
            yaml.string() + ": mesh: " + (kData / "part_100m.stl").string() +
                ": the part is 103.9 m across, more than 2 m: wrong units? A mesh in millimetres needs scale: 0.001");
  const ObjectModel ok = load_model(kData / "right_units.yaml");
  EXPECT_NEAR(ok.boundary_box.half_extents.maxCoeff(), 0.050, 1e-9);
}

TEST(ModelIoBadInput, UnknownMeshFormat) {
  const std::string msg = model_io_error([] { load_model(kData / "unknown_format.yaml"); });
  EXPECT_THAT(msg, StartsWith((kData / "part.notamesh").string() + ": unknown mesh format '.notamesh'"));
}

TEST(ModelIoBadInput, OpenMeshLoadsForRecognitionButIsNoDynamicBody) {
  std::vector<std::string> warnings;
  const ObjectModel m = load_model(kData / "open_box.yaml", {}, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("open_box.stl: mesh is not watertight"));
  EXPECT_EQ(m.planes.size(), 5u);
  std::string why;
  EXPECT_FALSE(usable_as_dynamic_body(m, &why));
  EXPECT_EQ(why, (kData / "open_box.yaml").string() +
                     ": mesh is not watertight and the model has no convex parts: it cannot be a dynamic body (add "
                     "convex_parts to the model file)");
}

TEST(ModelIoBadInput, DensityAndMassTogether) {
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "density_and_mass.yaml"); }),
            (kData / "density_and_mass.yaml").string() + ":4: mass: give density or mass, not both");
}

TEST(ModelIoBadInput, NotANumber) {
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "bad_number.yaml"); }),
            (kData / "bad_number.yaml").string() + ":3: density: expected a number, got 'heavy'");
}

TEST(ModelIoBadInput, MissingMesh) {
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "missing_mesh.yaml"); }),
            (kData / "missing_mesh.yaml").string() + ":1: mesh: missing");
}

TEST(ModelIoBadInput, OverrideMatchingNothing) {
  EXPECT_EQ(model_io_error([] { load_model(kData / "bad_override.yaml"); }),
            (kData / "bad_override.yaml").string() + ": plane_overrides[0]: no extracted plane has normal [0.6, 0.8, 0]");
}

TEST(ModelIoBadInput, JawOpeningSmallerThanTheContactDistance) {
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "bad_grasp.yaml"); }),
            (kData / "bad_grasp.yaml").string() + ":7: grasps[0].jaw_opening: must be at least the contact distance 0.03 m");
}

TEST(ModelIoBadInput, GraspQualityOutOfRange) {
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "bad_grasp_quality.yaml"); }),
            (kData / "bad_grasp_quality.yaml").string() + ":8: grasps[0].quality.score: expected a value in [0, 1], got '1.5'");
}

TEST(ModelIoBadInput, ApproachRangeWithoutAnApproach) {
  EXPECT_EQ(model_io_error([] { read_model_spec(kData / "bad_approach_range.yaml"); }),
            (kData / "bad_approach_range.yaml").string() +
                ":8: grasps[0].approach_range: needs a non-zero approach (the middle of the range)");
}

TEST(ModelIoBadInput, MalformedYaml) {
  EXPECT_THAT(model_io_error([] { read_model_spec(kData / "malformed.yaml"); }),
              StartsWith((kData / "malformed.yaml").string() + ":"));
  EXPECT_THAT(model_io_error([] { read_model_spec(kData / "malformed.yaml"); }), HasSubstr("invalid YAML"));
}

TEST(ModelIoBadInput, MissingFile) {
  EXPECT_THAT(model_io_error([] { load_model(kData / "no_such_model.yaml"); }),
              HasSubstr("no_such_model.yaml: file not found or not readable"));
}

}  // namespace
}  // namespace binpick
