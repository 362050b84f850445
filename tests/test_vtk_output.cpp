// VTK series for ParaView (app/run_output.hpp VtkWriter): a tiny scene of two crossed fibers on a
// plate under a ball, one frame written and read back: per-element LINE cells with their data,
// the ball as a vertex, the plates as discs, and the collections.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "app/run_output.hpp"

namespace fiberdem {
namespace {

// Fiber A lies on the plate "bottom" (10 um overlap), fiber B crosses it above: B's middle
// element overlaps A by 10 um and the ball by 10 um; B's end elements touch nothing (their
// closest gaps: 0.22 mm to A, 73 um to the ball). The fixed "lid" and the container touch nothing.
const std::string kScene = R"([run]
duration = 1e-3
gravity = [0.0, 0.0, 0.0]
[materials.resin]
density = 1200.0
youngs_modulus = 2.5e9
poisson_ratio = 0.3
[materials.steel]
density = 7800.0
youngs_modulus = 2e11
poisson_ratio = 0.3
[[fibers]]
material = "resin"
radius = 1e-3
start = [-3e-3, 0.0, 0.99e-3]
end = [3e-3, 0.0, 0.99e-3]
elements = 3
[[fibers]]
material = "resin"
radius = 1e-3
start = [0.0, -3e-3, 2.97e-3]
end = [0.0, 3e-3, 2.97e-3]
elements = 3
velocity = [0.0, 0.0, -0.1]
[[spheres]]
material = "steel"
radius = 5e-3
position = [0.0, 0.0, 8.96e-3]
velocity = [0.0, 0.0, -0.4]
[[planes]]
name = "bottom"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "steel"
mass = 0.005
[[planes]]
name = "lid"
point = [0.0, 0.0, 0.02]
normal = [0.0, 0.0, -1.0]
material = "steel"
[[cylinders]]
name = "container"
point = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 0.01
material = "steel"
)";

/// A legacy-VTK ASCII polydata file as written by VtkWriter.
struct VtkFile {
  std::string title;
  std::vector<Vec3> points;
  std::string cell_kind;  ///< LINES, VERTICES or POLYGONS
  std::vector<std::vector<std::size_t>> cells;
  std::map<std::string, std::vector<double>> point_data, cell_data;
};

VtkFile read_vtk(const std::filesystem::path& file) {
  VtkFile f;
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  std::string line, token;
  std::getline(in, line);
  EXPECT_EQ(line, "# vtk DataFile Version 3.0");
  std::getline(in, f.title);
  in >> token;
  EXPECT_EQ(token, "ASCII");
  in >> token >> line;
  EXPECT_EQ(token + " " + line, "DATASET POLYDATA");
  std::map<std::string, std::vector<double>>* data = nullptr;
  std::size_t count = 0;
  while (in >> token) {
    if (token == "POINTS") {
      std::size_t n = 0;
      in >> n >> token;
      f.points.resize(n);
      for (Vec3& p : f.points) in >> p.x() >> p.y() >> p.z();
    } else if (token == "LINES" || token == "VERTICES" || token == "POLYGONS") {
      std::size_t n = 0, size = 0;
      in >> n >> size;
      f.cell_kind = token;
      f.cells.resize(n);
      std::size_t read = 0;
      for (auto& c : f.cells) {
        std::size_t k = 0;
        in >> k;
        c.resize(k);
        for (std::size_t& i : c) in >> i;
        read += k + 1;
      }
      EXPECT_EQ(read, size) << token;
    } else if (token == "POINT_DATA" || token == "CELL_DATA") {
      in >> count;
      data = token == "POINT_DATA" ? &f.point_data : &f.cell_data;
    } else if (token == "SCALARS" && data) {
      std::string name, type, lookup, table;
      int components = 0;
      in >> name >> type >> components >> lookup >> table;
      EXPECT_EQ(components, 1);
      EXPECT_EQ(lookup, "LOOKUP_TABLE");
      std::vector<double>& values = (*data)[name];
      values.resize(count);
      for (double& v : values) in >> v;
    } else {
      ADD_FAILURE() << file << ": unexpected " << token;
      break;
    }
    EXPECT_FALSE(in.fail()) << file << " after " << token;
  }
  return f;
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A fresh, empty directory for one test.
std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / ("fiberdem_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

TEST(VtkWriter, SceneFrameCarriesElementsBallPlatesAndCollections) {
  const CaseSpec spec = parse_case(kScene, "vtk_scene.toml");
  const BuiltModel model = build_model(spec);
  ASSERT_NE(model.contacts, nullptr);
  const auto dir = fresh_dir("vtk_scene");
  VtkWriter vtk(dir, model, spec);
  const double t = 1.5e-4;
  vtk.write_frame(model.system->initial_state(), t, 7);
  vtk.finish();

  // Fibers: one LINE of two points per element, A's elements 0-2, then B's 3-5.
  const VtkFile fib = read_vtk(dir / "fibers_00007.vtk");
  EXPECT_NE(fib.title.find("t = 0.00015 s"), std::string::npos) << fib.title;
  const std::size_t elements = 6;
  ASSERT_EQ(fib.points.size(), 2 * elements);
  EXPECT_EQ(fib.cell_kind, "LINES");
  ASSERT_EQ(fib.cells.size(), elements);
  for (std::size_t k = 0; k < elements; ++k)
    EXPECT_EQ(fib.cells[k], (std::vector<std::size_t>{2 * k, 2 * k + 1}));
  // The axis ends: A from x = -3 mm in steps of 2 mm, B from y = -3 mm.
  for (int e = 0; e < 3; ++e) {
    const double a = -3e-3 + 2e-3 * e;
    EXPECT_LT((fib.points[2 * e] - Vec3(a, 0.0, 0.99e-3)).norm(), 1e-12);
    EXPECT_LT((fib.points[2 * e + 1] - Vec3(a + 2e-3, 0.0, 0.99e-3)).norm(), 1e-12);
    EXPECT_LT((fib.points[6 + 2 * e] - Vec3(0.0, a, 2.97e-3)).norm(), 1e-12);
    EXPECT_LT((fib.points[7 + 2 * e] - Vec3(0.0, a + 2e-3, 2.97e-3)).norm(), 1e-12);
  }
  ASSERT_EQ(fib.point_data.count("radius"), 1u);
  ASSERT_EQ(fib.point_data.count("fiber"), 1u);
  for (std::size_t p = 0; p < 2 * elements; ++p) {
    EXPECT_DOUBLE_EQ(fib.point_data.at("radius")[p], 1e-3);
    EXPECT_EQ(fib.point_data.at("fiber")[p], p < elements ? 0.0 : 1.0);
  }
  for (const char* name : {"fiber", "element", "contact_force", "speed"})
    ASSERT_EQ(fib.cell_data.count(name), 1u) << name;
  const std::vector<double>& force = fib.cell_data.at("contact_force");
  const std::vector<double>& speed = fib.cell_data.at("speed");
  for (std::size_t k = 0; k < elements; ++k) {
    EXPECT_EQ(fib.cell_data.at("fiber")[k], k < 3 ? 0.0 : 1.0);
    EXPECT_EQ(fib.cell_data.at("element")[k], static_cast<double>(k % 3));
    EXPECT_NEAR(speed[k], k < 3 ? 0.0 : 0.1, 1e-12);
  }
  for (std::size_t k = 0; k < 3; ++k) EXPECT_GT(force[k], 0.0) << "A's element " << k;
  EXPECT_GT(force[4], 0.0);
  EXPECT_EQ(force[3], 0.0);
  EXPECT_EQ(force[5], 0.0);

  // The ball: one vertex at its centre.
  const VtkFile sph = read_vtk(dir / "spheres_00007.vtk");
  ASSERT_EQ(sph.points.size(), 1u);
  EXPECT_LT((sph.points[0] - Vec3(0.0, 0.0, 8.96e-3)).norm(), 1e-15);
  EXPECT_EQ(sph.cell_kind, "VERTICES");
  ASSERT_EQ(sph.cells.size(), 1u);
  EXPECT_EQ(sph.cells[0], std::vector<std::size_t>{0});
  for (const char* name : {"radius", "speed", "contact_force"})
    ASSERT_EQ(sph.point_data.count(name), 1u) << name;
  EXPECT_DOUBLE_EQ(sph.point_data.at("radius")[0], 5e-3);
  EXPECT_NEAR(sph.point_data.at("speed")[0], 0.4, 1e-12);
  const double ball = sph.point_data.at("contact_force")[0];
  EXPECT_GT(ball, 0.0);

  // Plates: the plate "bottom" and the fixed "lid", discs of the container's radius.
  const VtkFile pl = read_vtk(dir / "plates_00007.vtk");
  EXPECT_EQ(pl.cell_kind, "POLYGONS");
  ASSERT_EQ(pl.cells.size(), 2u);
  ASSERT_EQ(pl.points.size(), 2 * pl.cells[0].size());
  EXPECT_GE(pl.cells[0].size(), 16u);
  for (std::size_t i = 0; i < 2; ++i)
    for (std::size_t p : pl.cells[i]) {
      ASSERT_LT(p, pl.points.size());
      const Vec3& x = pl.points[p];
      EXPECT_NEAR(x.z(), i == 0 ? 0.0 : 0.02, 1e-15);
      EXPECT_NEAR(std::hypot(x.x(), x.y()), 0.01, 1e-12);
    }
  ASSERT_EQ(pl.cell_data.count("plate"), 1u);
  ASSERT_EQ(pl.cell_data.count("normal_force"), 1u);
  EXPECT_EQ(pl.cell_data.at("plate"), (std::vector<double>{0.0, 1.0}));
  const double bottom = pl.cell_data.at("normal_force")[0];
  EXPECT_GT(bottom, 0.0);
  EXPECT_EQ(pl.cell_data.at("normal_force")[1], 0.0);

  // Each touching point counts for both of its bodies: A carries the plate's force and the
  // fiber-fiber force, B's middle element that and the ball's.
  const double fiber_fiber = force[4] - ball;
  EXPECT_GT(fiber_fiber, 0.0);
  EXPECT_NEAR(force[0] + force[1] + force[2], bottom + fiber_fiber, 1e-9 * bottom);
  EXPECT_NEAR(force[0], force[2], 1e-9 * bottom);

  // Collections and the legend.
  for (const char* series : {"fibers", "spheres", "plates"}) {
    const std::string pvd = read_text(dir / (std::string(series) + ".pvd"));
    EXPECT_NE(pvd.find("<VTKFile type=\"Collection\""), std::string::npos) << series;
    EXPECT_NE(pvd.find("timestep=\"0.00015\" file=\"" + std::string(series) + "_00007.vtk\""),
              std::string::npos)
        << pvd;
  }
  for (const char* series : {"fibers", "spheres", "plates"}) {
    const auto j = nlohmann::json::parse(read_text(dir / (std::string(series) + ".vtk.series")));
    EXPECT_EQ(j.at("file-series-version"), "1.0");
    ASSERT_EQ(j.at("files").size(), 1u) << series;
    EXPECT_EQ(j["files"][0].at("name"), std::string(series) + "_00007.vtk");
    EXPECT_EQ(j["files"][0].at("time").get<double>(), t);
  }
  EXPECT_NE(read_text(dir / "plates.pvd").find("0 = bottom (plate); 1 = lid (fixed)"),
            std::string::npos);
  const std::string legend = read_text(dir / "plates.txt");
  EXPECT_NE(legend.find("\n0 bottom plate\n1 lid fixed\n"), std::string::npos) << legend;
  std::filesystem::remove_all(dir);
}

TEST(VtkWriter, FibersOnlyWithoutContactModelHaveZeroForces) {
  const CaseSpec spec = parse_case(kScene, "vtk_scene.toml");
  const BuiltModel model = build_model(spec);
  const auto dir = fresh_dir("vtk_fibers_only");
  VtkWriter vtk(dir, *model.system);
  vtk.write_frame(model.system->initial_state(), 0.0, 0);
  vtk.finish();
  const VtkFile fib = read_vtk(dir / "fibers_00000.vtk");
  ASSERT_EQ(fib.cells.size(), 6u);
  ASSERT_EQ(fib.cell_data.count("contact_force"), 1u);
  for (double f : fib.cell_data.at("contact_force")) EXPECT_EQ(f, 0.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "fibers.pvd"));
  EXPECT_FALSE(std::filesystem::exists(dir / "spheres_00000.vtk"));
  EXPECT_FALSE(std::filesystem::exists(dir / "plates_00000.vtk"));
  EXPECT_FALSE(std::filesystem::exists(dir / "spheres.pvd"));
  EXPECT_FALSE(std::filesystem::exists(dir / "plates.pvd"));
  EXPECT_TRUE(std::filesystem::exists(dir / "fibers.vtk.series"));
  std::filesystem::remove_all(dir);
}

TEST(VtkWriter, RejectsACaseThatIsNotTheModels) {
  const CaseSpec spec = parse_case(kScene, "vtk_scene.toml");
  const BuiltModel model = build_model(spec);
  const auto dir = fresh_dir("vtk_mismatch");
  CaseSpec no_ball = spec;
  no_ball.spheres.clear();
  EXPECT_THROW((VtkWriter(dir, model, no_ball)), std::invalid_argument);
  CaseSpec no_plate = spec;
  no_plate.planes.front().mass.reset();
  EXPECT_THROW((VtkWriter(dir, model, no_plate)), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fiberdem
