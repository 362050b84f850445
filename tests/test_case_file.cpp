// Case-file reader: vocabulary, validation messages (file, line, key) and --set overrides.
#include "app/case_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

namespace fiberdem {
namespace {

const std::string kFile = "case.toml";

// A run and one material: the smallest valid case, which the error cases extend.
const std::string kHead = R"([run]
duration = 1.0

[materials.resin]
density = 1200
youngs_modulus = 1e9
)";

const std::string kFiber = R"(
[[fibers]]
material = "resin"
radius = 1e-4
start = [0, 0, 0]
end = [0, 0, 0.01]
elements = 10
)";

const std::string kFullCase = R"(# every key of the vocabulary
[run]
duration = 2
output_interval = 0.01
seed = 42
gravity = [0, 0, -9.81]
global_damping = 0.5

[integrator]
method = "ida"
linear_solver = "petsc"
rtol = 1e-6
atol = {position = 1e-9, orientation = 1e-6, velocity = 1e-5, angular_velocity = 1e-3}
dt = 1e-7
safety = 0.5
max_step = 1e-3
order = 3

[materials.resin]
density = 1200
youngs_modulus = 1e9
poisson_ratio = 0.35
restitution = 0.4
friction = 0.3
bond_modulus = 2e9
bond_damping = 0.05

[materials.steel]
density = 7800
youngs_modulus = 2e11

[[fibers]]
material = "resin"
radius = 1e-4
start = [0, 0, 0]
end = [0, 0, 0.01]
elements = 10
clamp = "start"
velocity = [0.1, 0, 0]

[[fibers]]
material = "resin"
radius = 2e-4
start = [0.001, 0, 0]
end = [0.001, 0.01, 0]
elements = 5

[[spheres]]
material = "steel"
radius = 0.02
position = [0, 0, 0.05]
velocity = [0, 0, -0.4]
angular_velocity = [0, 1, 0]
fixed = true

[[planes]]
name = "bottom"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "steel"

[[planes]]
name = "top"
point = [0, 0, 0.03]
normal = [0, 0, -1]
material = "steel"
mass = 0.5

[[cylinders]]
name = "container"
point = [0, 0, 0]
axis = [0, 0, 1]
radius = 0.05
material = "steel"

[[loads]]
fiber = 1
at = "start"
force = [0, 0, -1e-3]
moment = [0, 1e-6, 0]
ramp = 0.1

[packing]
container_radius = 0.05
height = 0.1
aspect_ratio = 20
fiber_diameter = 1e-3
count = 500
elements_per_fiber = 4
material = "resin"

[output]
dir = "out/full"
vtk = true
)";

/// Line (from 1) of the first line of text containing the marker "#!".
int marked_line(const std::string& text) {
  const auto at = text.find("#!");
  if (at == std::string::npos) return 0;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

/// The message of the CaseError that parsing throws, or "" when it throws none.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_case(text, kFile, overrides);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

TEST(CaseFile, FullCaseParsesIntoTheRightValues) {
  const CaseSpec c = parse_case(kFullCase, kFile);
  EXPECT_EQ(c.source, kFile);
  EXPECT_DOUBLE_EQ(c.run.duration, 2.0);
  EXPECT_DOUBLE_EQ(c.run.output_interval, 0.01);
  EXPECT_EQ(c.run.seed, 42);
  EXPECT_EQ(c.run.gravity, (Vector3{0, 0, -9.81}));
  EXPECT_DOUBLE_EQ(c.run.global_damping, 0.5);

  EXPECT_EQ(c.integrator.method, "ida");
  EXPECT_EQ(c.integrator.linear_solver, "petsc");
  EXPECT_DOUBLE_EQ(c.integrator.rtol, 1e-6);
  EXPECT_EQ(c.integrator.atol.position, 1e-9);
  EXPECT_EQ(c.integrator.atol.orientation, 1e-6);
  EXPECT_EQ(c.integrator.atol.velocity, 1e-5);
  EXPECT_EQ(c.integrator.atol.angular_velocity, 1e-3);
  EXPECT_EQ(c.integrator.dt, 1e-7);
  EXPECT_DOUBLE_EQ(c.integrator.safety, 0.5);
  EXPECT_EQ(c.integrator.max_step, 1e-3);
  EXPECT_EQ(c.integrator.order, 3);

  ASSERT_EQ(c.materials.size(), 2u);
  const MaterialSpec& resin = c.materials.at("resin");
  EXPECT_EQ(resin.name, "resin");
  EXPECT_DOUBLE_EQ(resin.density, 1200);
  EXPECT_DOUBLE_EQ(resin.youngs_modulus, 1e9);
  EXPECT_DOUBLE_EQ(resin.poisson_ratio, 0.35);
  EXPECT_DOUBLE_EQ(resin.restitution, 0.4);
  EXPECT_DOUBLE_EQ(resin.friction, 0.3);
  EXPECT_EQ(resin.bond_modulus, 2e9);
  EXPECT_DOUBLE_EQ(resin.bond_damping, 0.05);
  const MaterialSpec& steel = c.materials.at("steel");
  EXPECT_DOUBLE_EQ(steel.poisson_ratio, 0.3);
  EXPECT_FALSE(steel.bond_modulus.has_value());

  ASSERT_EQ(c.fibers.size(), 2u);
  EXPECT_EQ(c.fibers[0].material, "resin");
  EXPECT_DOUBLE_EQ(c.fibers[0].radius, 1e-4);
  EXPECT_EQ(c.fibers[0].start, (Vector3{0, 0, 0}));
  EXPECT_EQ(c.fibers[0].end, (Vector3{0, 0, 0.01}));
  EXPECT_EQ(c.fibers[0].elements, 10);
  EXPECT_EQ(c.fibers[0].clamp, Clamp::start);
  EXPECT_EQ(c.fibers[0].velocity, (Vector3{0.1, 0, 0}));
  EXPECT_EQ(c.fibers[0].line, 32);
  EXPECT_EQ(c.fibers[1].clamp, Clamp::none);
  EXPECT_EQ(c.fibers[1].velocity, (Vector3{0, 0, 0}));

  ASSERT_EQ(c.spheres.size(), 1u);
  EXPECT_EQ(c.spheres[0].material, "steel");
  EXPECT_DOUBLE_EQ(c.spheres[0].radius, 0.02);
  EXPECT_EQ(c.spheres[0].position, (Vector3{0, 0, 0.05}));
  EXPECT_EQ(c.spheres[0].velocity, (Vector3{0, 0, -0.4}));
  EXPECT_EQ(c.spheres[0].angular_velocity, (Vector3{0, 1, 0}));
  EXPECT_TRUE(c.spheres[0].fixed);

  ASSERT_EQ(c.planes.size(), 2u);
  EXPECT_EQ(c.planes[0].name, "bottom");
  EXPECT_EQ(c.planes[0].normal, (Vector3{0, 0, 1}));
  EXPECT_FALSE(c.planes[0].mass.has_value());
  EXPECT_EQ(c.planes[1].name, "top");
  EXPECT_EQ(c.planes[1].point, (Vector3{0, 0, 0.03}));
  EXPECT_EQ(c.planes[1].material, "steel");
  EXPECT_EQ(c.planes[1].mass, 0.5);

  ASSERT_EQ(c.cylinders.size(), 1u);
  EXPECT_EQ(c.cylinders[0].name, "container");
  EXPECT_EQ(c.cylinders[0].axis, (Vector3{0, 0, 1}));
  EXPECT_DOUBLE_EQ(c.cylinders[0].radius, 0.05);

  ASSERT_EQ(c.loads.size(), 1u);
  EXPECT_EQ(c.loads[0].fiber, 1);
  EXPECT_EQ(c.loads[0].at, LoadPoint::start);
  EXPECT_EQ(c.loads[0].force, (Vector3{0, 0, -1e-3}));
  EXPECT_EQ(c.loads[0].moment, (Vector3{0, 1e-6, 0}));
  EXPECT_DOUBLE_EQ(c.loads[0].ramp, 0.1);

  ASSERT_TRUE(c.packing.has_value());
  EXPECT_DOUBLE_EQ(c.packing->container_radius, 0.05);
  EXPECT_DOUBLE_EQ(c.packing->height, 0.1);
  EXPECT_DOUBLE_EQ(c.packing->aspect_ratio, 20);
  EXPECT_DOUBLE_EQ(c.packing->fiber_diameter, 1e-3);
  EXPECT_EQ(c.packing->count, 500);
  EXPECT_EQ(c.packing->elements_per_fiber, 4);
  EXPECT_EQ(c.packing->material, "resin");

  EXPECT_EQ(c.output.dir, "out/full");
  EXPECT_TRUE(c.output.vtk);
}

TEST(CaseFile, DefaultsOfAMinimalCase) {
  const CaseSpec c = parse_case(kHead + kFiber, kFile);
  EXPECT_DOUBLE_EQ(c.run.output_interval, 0.01);  // duration / 100
  EXPECT_EQ(c.run.gravity, (Vector3{0, 0, 0}));
  EXPECT_EQ(c.integrator.method, "imex");
  EXPECT_EQ(c.integrator.linear_solver, "klu");
  EXPECT_FALSE(c.integrator.dt.has_value());
  EXPECT_FALSE(c.integrator.atol.position.has_value());
  EXPECT_FALSE(c.packing.has_value());
  EXPECT_EQ(c.output.dir, "out");
  EXPECT_FALSE(c.output.vtk);
  EXPECT_DOUBLE_EQ(c.materials.at("resin").restitution, 0.5);
}

TEST(CaseFile, ScalarAtolSetsThePositionTolerance) {
  const CaseSpec c = parse_case(kHead + "[integrator]\natol = 1e-8\n", kFile);
  EXPECT_EQ(c.integrator.atol.position, 1e-8);
  EXPECT_FALSE(c.integrator.atol.velocity.has_value());
}

TEST(CaseFile, InlineArrayOfTablesWorksLikeDoubleBrackets) {
  const std::string fibers =
      R"(fibers = [{material = "resin", radius = 1e-4, start = [0, 0, 0], end = [1, 0, 0], )"
      R"(elements = 3}])";
  const CaseSpec c = parse_case(fibers + "\n" + kHead, kFile);
  ASSERT_EQ(c.fibers.size(), 1u);
  EXPECT_EQ(c.fibers[0].elements, 3);
}

// ---------------------------------------------------------------------------------------------
// Bad input: each gives a CaseError naming the file, the line marked "#!" and the key.

struct BadCase {
  std::string name;
  std::string text;
  std::string key;      // dotted key the message must name
  std::string problem;  // further text the message must contain
};

void PrintTo(const BadCase& c, std::ostream* os) {
  *os << c.name;
}

class BadInput : public testing::TestWithParam<BadCase> {};

TEST_P(BadInput, MessageNamesFileLineAndKey) {
  const BadCase& c = GetParam();
  const int line = marked_line(c.text);
  ASSERT_GT(line, 0) << "test case has no #! marker";
  const std::string message = error_of(c.text);
  ASSERT_FALSE(message.empty()) << "no CaseError";
  EXPECT_NE(message.find(kFile + ":" + std::to_string(line) + ": "), std::string::npos) << message;
  EXPECT_NE(message.find(c.key), std::string::npos) << message;
  EXPECT_NE(message.find(c.problem), std::string::npos) << message;
}

std::string fiber_with(const std::string& lines) {
  return kHead + "\n[[fibers]] #!\n" + lines;
}

const std::string kFiberBody = R"(material = "resin"
radius = 1e-4
start = [0, 0, 0]
end = [0, 0, 0.01]
elements = 10
)";

/// kFiberBody without the line that starts with `key =`.
std::string fiber_without(const std::string& key) {
  std::string body;
  std::istringstream in(kFiberBody);
  for (std::string l; std::getline(in, l);)
    if (!l.starts_with(key + " =")) body += l + "\n";
  return fiber_with(body);
}

std::vector<BadCase> bad_cases() {
  const std::string m = R"(material = "resin")";
  std::vector<BadCase> cases = {
      // syntax and structure
      {"SyntaxError", "[run]\nduration = #!\n", "", "syntax error"},
      {"UnknownTopLevelTable", kHead + "[integrater] #!\nmethod = \"cvode\"\n", "integrater",
       "did you mean 'integrator'?"},
      {"UnknownKeySuggests", kHead + "[integrator]\nmetod = \"cvode\" #!\n", "integrator.metod",
       "unknown key; did you mean 'method'?"},
      {"UnknownKeyInFiber", kHead + kFiber + "radus = 1 #!\n", "fibers.0.radus",
       "did you mean 'radius'?"},
      {"UnknownKeyListsValidOnes", kHead + "[output]\nxyzzy = 1 #!\n", "output.xyzzy",
       "valid keys are: dir, vtk"},
      {"UnknownAtolKey", kHead + "[integrator]\natol = {pos = 1e-9} #!\n", "integrator.atol.pos",
       "did you mean 'position'?"},
      {"FibersNotArray", kHead + "[fibers] #!\nradius = 1\n", "fibers",
       "expected an array of tables"},
      {"MaterialNotTable", "[run]\nduration = 1\n[materials]\nresin = 3 #!\n", "materials.resin",
       "expected a table, got an integer"},
      // [run]
      {"WrongType", "[run]\nduration = \"long\" #!\n", "run.duration",
       "expected a number, got a string"},
      {"MissingDuration", "[run] #!\nseed = 1\n", "run.duration", "missing required key"},
      {"MissingRunTable", "[output] #!\ndir = \"x\"\n", "run.duration", "missing required key"},
      {"ZeroDuration", "[run]\nduration = 0 #!\n", "run.duration", "must be > 0"},
      {"NegativeOutputInterval", "[run]\nduration = 1\noutput_interval = -1 #!\n",
       "run.output_interval", "must be > 0"},
      {"ShortVector", "[run]\nduration = 1\ngravity = [0, -9.81] #!\n", "run.gravity",
       "expected an array of 3 numbers, got 2 elements"},
      {"VectorElementType", "[run]\nduration = 1\ngravity = [0, \"down\", 0] #!\n", "run.gravity",
       "element 1: expected a number, got a string"},
      {"NegativeGlobalDamping", "[run]\nduration = 1\nglobal_damping = -1 #!\n",
       "run.global_damping", "must be >= 0"},
      {"FloatSeed", "[run]\nduration = 1\nseed = 1.5 #!\n", "run.seed",
       "expected an integer, got a floating-point number"},
      // [integrator]
      {"UnknownMethod", kHead + "[integrator]\nmethod = \"cvod\" #!\n", "integrator.method",
       "unknown value 'cvod'; did you mean 'cvode'?"},
      {"UnknownLinearSolver", kHead + "[integrator]\nlinear_solver = \"mumps\" #!\n",
       "integrator.linear_solver", "expected one of: klu, petsc"},
      {"ZeroRtol", kHead + "[integrator]\nrtol = 0 #!\n", "integrator.rtol", "must be > 0"},
      {"NegativeAtol", kHead + "[integrator]\natol = -1e-9 #!\n", "integrator.atol", "must be > 0"},
      {"ZeroAtolComponent", kHead + "[integrator]\natol = {position = 1e-9, velocity = 0} #!\n",
       "integrator.atol.velocity", "must be > 0"},
      {"AtolString", kHead + "[integrator]\natol = \"tight\" #!\n", "integrator.atol",
       "expected a number or a table"},
      {"ZeroDt", kHead + "[integrator]\ndt = 0 #!\n", "integrator.dt", "must be > 0"},
      {"FloatOrder", kHead + "[integrator]\norder = 2.5 #!\n", "integrator.order",
       "expected an integer"},
      // [materials.NAME]
      {"MissingDensity", "[run]\nduration = 1\n[materials.resin] #!\nyoungs_modulus = 1e9\n",
       "materials.resin.density", "missing required key"},
      {"MissingYoungsModulus", "[run]\nduration = 1\n[materials.resin] #!\ndensity = 1\n",
       "materials.resin.youngs_modulus", "missing required key"},
      {"ZeroDensity", kHead + "[materials.glass]\ndensity = 0 #!\nyoungs_modulus = 1\n",
       "materials.glass.density", "must be > 0"},
      {"NegativeModulus", kHead + "[materials.glass]\ndensity = 1\nyoungs_modulus = -1 #!\n",
       "materials.glass.youngs_modulus", "must be > 0"},
      {"ZeroBondModulus", kHead + "bond_modulus = 0 #!\n", "materials.resin.bond_modulus",
       "must be > 0"},
      {"PoissonTooLarge", kHead + "poisson_ratio = 0.5 #!\n", "materials.resin.poisson_ratio",
       "must be in (-1, 0.5)"},
      {"PoissonTooSmall", kHead + "poisson_ratio = -1 #!\n", "materials.resin.poisson_ratio",
       "must be in (-1, 0.5)"},
      {"ZeroRestitution", kHead + "restitution = 0 #!\n", "materials.resin.restitution",
       "must be in (0, 1]"},
      {"RestitutionAboveOne", kHead + "restitution = 1.5 #!\n", "materials.resin.restitution",
       "must be in (0, 1]"},
      {"NegativeFriction", kHead + "friction = -0.1 #!\n", "materials.resin.friction",
       "must be >= 0"},
      {"NegativeBondDamping", kHead + "bond_damping = -1 #!\n", "materials.resin.bond_damping",
       "must be >= 0"},
      // [[fibers]]
      {"FiberMissingMaterial", fiber_without("material"), "fibers.0.material",
       "missing required key"},
      {"FiberMissingRadius", fiber_without("radius"), "fibers.0.radius", "missing required key"},
      {"FiberMissingStart", fiber_without("start"), "fibers.0.start", "missing required key"},
      {"FiberMissingEnd", fiber_without("end"), "fibers.0.end", "missing required key"},
      {"FiberMissingElements", fiber_without("elements"), "fibers.0.elements",
       "missing required key"},
      {"FiberZeroRadius",
       kHead + kFiber + "[[fibers]]\n" + m +
           "\nradius = 0 #!\nstart = [0,0,0]\nend = [1,0,0]\nelements = 1\n",
       "fibers.1.radius", "must be > 0"},
      {"FiberZeroElements",
       kHead + "[[fibers]]\n" + m +
           "\nradius = 1\nstart = [0,0,0]\nend = [1,0,0]\nelements = 0 #!\n",
       "fibers.0.elements", "must be > 0"},
      {"FiberZeroLength",
       kHead + "[[fibers]]\n" + m +
           "\nradius = 1\nstart = [1,2,3]\nend = [1,2,3] #!\nelements = 2\n",
       "fibers.0.end", "zero-length fiber"},
      {"FiberUnknownMaterial", kHead + "[[fibers]]\nmaterial = \"resn\" #!\n", "fibers.0.material",
       "unknown material 'resn'; did you mean 'resin'?"},
      {"FiberUnknownClamp", kHead + kFiber + "clamp = \"both\" #!\n", "fibers.0.clamp",
       "unknown value 'both'; expected one of: none, start, end"},
      {"FiberVelocityType", kHead + kFiber + "velocity = 1 #!\n", "fibers.0.velocity",
       "expected an array of 3 numbers, got an integer"},
      // [[spheres]]
      {"SphereMissingMaterial", kHead + "[[spheres]] #!\nradius = 1\nposition = [0,0,0]\n",
       "spheres.0.material", "missing required key"},
      {"SphereMissingRadius", kHead + "[[spheres]] #!\n" + m + "\nposition = [0,0,0]\n",
       "spheres.0.radius", "missing required key"},
      {"SphereMissingPosition", kHead + "[[spheres]] #!\n" + m + "\nradius = 1\n",
       "spheres.0.position", "missing required key"},
      {"SphereZeroRadius", kHead + "[[spheres]]\n" + m + "\nradius = 0 #!\nposition = [0,0,0]\n",
       "spheres.0.radius", "must be > 0"},
      {"SphereUnknownMaterial", kHead + "[[spheres]]\nmaterial = \"steel\" #!\n",
       "spheres.0.material", "unknown material 'steel'"},
      {"SphereFixedType",
       kHead + "[[spheres]]\n" + m + "\nradius = 1\nposition = [0,0,0]\nfixed = 1 #!\n",
       "spheres.0.fixed", "expected a boolean, got an integer"},
      // [[planes]]
      {"PlaneMissingName", kHead + "[[planes]] #!\npoint = [0,0,0]\nnormal = [0,0,1]\n" + m,
       "planes.0.name", "missing required key"},
      {"PlaneMissingPoint", kHead + "[[planes]] #!\nname = \"a\"\nnormal = [0,0,1]\n" + m,
       "planes.0.point", "missing required key"},
      {"PlaneMissingNormal", kHead + "[[planes]] #!\nname = \"a\"\npoint = [0,0,0]\n" + m,
       "planes.0.normal", "missing required key"},
      {"PlaneMissingMaterial",
       kHead + "[[planes]] #!\nname = \"a\"\npoint = [0,0,0]\nnormal = [0,0,1]\n",
       "planes.0.material", "missing required key"},
      {"PlaneZeroNormal",
       kHead + "[[planes]]\nname = \"a\"\npoint = [0,0,0]\nnormal = [0,0,0] #!\n",
       "planes.0.normal", "must not be the zero vector"},
      {"PlaneUnknownMaterial",
       kHead + "[[planes]]\nname = \"a\"\npoint = [0,0,0]\nnormal = [0,0,1]\nmaterial = \"x\" #!\n",
       "planes.0.material", "unknown material 'x'"},
      {"PlaneZeroMass",
       kHead + "[[planes]]\nname = \"a\"\npoint = [0,0,0]\nnormal = [0,0,1]\n" + m +
           "\nmass = 0 #!\n",
       "planes.0.mass", "must be > 0"},
      {"DuplicatePlaneNames",
       kHead + "[[planes]]\nname = \"a\"\npoint = [0,0,0]\nnormal = [0,0,1]\n" + m +
           "\n[[planes]]\nname = \"a\" #!\npoint = [0,0,1]\nnormal = [0,0,-1]\n" + m + "\n",
       "planes.1.name", "duplicate name 'a'"},
      // [[cylinders]]
      {"CylinderMissingName", kHead + "[[cylinders]] #!\npoint = [0,0,0]\n", "cylinders.0.name",
       "missing required key"},
      {"CylinderMissingPoint", kHead + "[[cylinders]] #!\nname = \"c\"\n", "cylinders.0.point",
       "missing required key"},
      {"CylinderMissingAxis", kHead + "[[cylinders]] #!\nname = \"c\"\npoint = [0,0,0]\n",
       "cylinders.0.axis", "missing required key"},
      {"CylinderMissingRadius",
       kHead + "[[cylinders]] #!\nname = \"c\"\npoint = [0,0,0]\naxis = [0,0,1]\n",
       "cylinders.0.radius", "missing required key"},
      {"CylinderMissingMaterial",
       kHead + "[[cylinders]] #!\nname = \"c\"\npoint = [0,0,0]\naxis = [0,0,1]\nradius = 1\n",
       "cylinders.0.material", "missing required key"},
      {"CylinderZeroAxis",
       kHead + "[[cylinders]]\nname = \"c\"\npoint = [0,0,0]\naxis = [0,0,0] #!\nradius = 1\n",
       "cylinders.0.axis", "must not be the zero vector"},
      {"CylinderZeroRadius",
       kHead + "[[cylinders]]\nname = \"c\"\npoint = [0,0,0]\naxis = [0,0,1]\nradius = 0 #!\n",
       "cylinders.0.radius", "must be > 0"},
      {"CylinderUnknownMaterial",
       kHead + "[[cylinders]]\nname = \"c\"\npoint = [0,0,0]\naxis = [0,0,1]\nradius = 1\n"
               "material = \"glas\" #!\n",
       "cylinders.0.material", "unknown material 'glas'"},
      // [[loads]]
      {"LoadMissingFiber", kHead + kFiber + "[[loads]] #!\nforce = [1,0,0]\n", "loads.0.fiber",
       "missing required key"},
      {"LoadOnMissingFiber", kHead + kFiber + "[[loads]]\nfiber = 1 #!\n", "loads.0.fiber",
       "no fiber 1 (the case has 1, numbered from 0)"},
      {"LoadNegativeFiber", kHead + kFiber + "[[loads]]\nfiber = -1 #!\n", "loads.0.fiber",
       "must be >= 0"},
      {"LoadUnknownAt", kHead + kFiber + "[[loads]]\nfiber = 0\nat = \"middle\" #!\n", "loads.0.at",
       "unknown value 'middle'"},
      {"LoadNegativeRamp", kHead + kFiber + "[[loads]]\nfiber = 0\nramp = -1 #!\n", "loads.0.ramp",
       "must be >= 0"},
      // [packing]
      {"PackingMissingCount",
       kHead + "[packing] #!\ncontainer_radius = 1\nheight = 1\naspect_ratio = 10\n"
               "fiber_diameter = 0.01\nelements_per_fiber = 4\nmaterial = \"resin\"\n",
       "packing.count", "missing required key"},
      {"PackingZeroCount",
       kHead + "[packing]\ncontainer_radius = 1\nheight = 1\naspect_ratio = 10\n"
               "fiber_diameter = 0.01\ncount = 0 #!\n",
       "packing.count", "must be > 0"},
      {"PackingUnknownMaterial",
       kHead +
           "[packing]\ncontainer_radius = 1\nheight = 1\naspect_ratio = 10\n"
           "fiber_diameter = 0.01\ncount = 3\nelements_per_fiber = 4\nmaterial = \"rasin\" #!\n",
       "packing.material", "did you mean 'resin'?"},
      // [output]
      {"OutputVtkType", kHead + "[output]\nvtk = \"yes\" #!\n", "output.vtk",
       "expected a boolean, got a string"},
      {"OutputDirType", kHead + "[output]\ndir = 1 #!\n", "output.dir",
       "expected a string, got an integer"},
  };
  return cases;
}

INSTANTIATE_TEST_SUITE_P(CaseFile, BadInput, testing::ValuesIn(bad_cases()),
                         [](const testing::TestParamInfo<BadCase>& p) { return p.param.name; });

// ---------------------------------------------------------------------------------------------
// Overrides

TEST(CaseFileOverride, Number) {
  const CaseSpec c =
      parse_case(kHead, kFile, {"run.duration=2", "materials.resin.bond_modulus=1e6"});
  EXPECT_DOUBLE_EQ(c.run.duration, 2.0);
  EXPECT_DOUBLE_EQ(c.run.output_interval, 0.02);
  EXPECT_EQ(c.materials.at("resin").bond_modulus, 1e6);
}

TEST(CaseFileOverride, UnquotedAndQuotedStrings) {
  const CaseSpec c = parse_case(
      kHead, kFile,
      {"integrator.method=explicit", "output.dir=out/a", "integrator.linear_solver = \"petsc\""});
  EXPECT_EQ(c.integrator.method, "explicit");
  EXPECT_EQ(c.output.dir, "out/a");
  EXPECT_EQ(c.integrator.linear_solver, "petsc");
}

TEST(CaseFileOverride, NestedPathCreatesTables) {
  const CaseSpec c =
      parse_case(kHead, kFile,
                 {"materials.steel.density=7800", "materials.steel.youngs_modulus=2e11",
                  "integrator.atol.velocity=1e-3", "output.vtk=true"});
  EXPECT_DOUBLE_EQ(c.materials.at("steel").density, 7800);
  EXPECT_EQ(c.integrator.atol.velocity, 1e-3);
  EXPECT_TRUE(c.output.vtk);
}

TEST(CaseFileOverride, ArrayIndexAndArrayValue) {
  const CaseSpec c = parse_case(kHead + kFiber + kFiber, kFile,
                                {"fibers.1.elements=20", "fibers.0.end=[0, 0.02, 0]",
                                 "run.gravity=[0, 0, -9.81]", "fibers.1.clamp=end"});
  EXPECT_EQ(c.fibers[0].elements, 10);
  EXPECT_EQ(c.fibers[1].elements, 20);
  EXPECT_EQ(c.fibers[1].clamp, Clamp::end);
  EXPECT_EQ(c.fibers[0].end, (Vector3{0, 0.02, 0}));
  EXPECT_EQ(c.run.gravity, (Vector3{0, 0, -9.81}));
}

TEST(CaseFileOverride, LaterOverrideWins) {
  const CaseSpec c = parse_case(kHead, kFile, {"run.duration=2", "run.duration=3"});
  EXPECT_DOUBLE_EQ(c.run.duration, 3.0);
}

void expect_override_error(const std::string& text, const std::vector<std::string>& overrides,
                           const std::vector<std::string>& parts) {
  const std::string message = error_of(text, overrides);
  ASSERT_FALSE(message.empty()) << "no CaseError for " << overrides.back();
  for (const auto& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message;
}

TEST(CaseFileOverride, Errors) {
  expect_override_error(kHead, {"run.duration"},
                        {"case.toml", "--set run.duration", "expected key=value"});
  expect_override_error(kHead, {"=3"}, {"--set =3", "empty key"});
  expect_override_error(kHead, {"run..duration=3"}, {"--set run..duration", "empty component"});
  expect_override_error(
      kHead + kFiber, {"fibers.5.elements=2"},
      {"--set fibers.5.elements", "index 5 is past the end of 'fibers' (1 elements)"});
  expect_override_error(kHead, {"spheres.0.radius=1"},
                        {"--set spheres.0.radius", "no array 'spheres'"});
  expect_override_error(kHead + kFiber, {"fibers.first.radius=1"},
                        {"--set fibers.first.radius", "expected an index, got 'first'"});
  expect_override_error(kHead, {"run.duration.unit=1"},
                        {"--set run.duration.unit", "'run.duration' is a floating-point number"});
}

TEST(CaseFileOverride, ValidationErrorsNameTheOverride) {
  expect_override_error(kHead, {"run.duration=-1"},
                        {"case.toml: --set run.duration: must be > 0 (got -1)"});
  expect_override_error(kHead, {"integrator.metod=cvode"},
                        {"case.toml: --set integrator.metod", "did you mean 'method'?"});
  expect_override_error(kHead, {"integrator.method=cvod"},
                        {"--set integrator.method", "did you mean 'cvode'?"});
  expect_override_error(kHead, {"output.vtk=yes"},
                        {"--set output.vtk", "expected a boolean, got a string"});
  // A table the override created: the missing key is blamed on the override.
  expect_override_error(kHead, {"materials.glass.density=1"},
                        {"case.toml: --set materials.glass.density: "
                         "materials.glass.youngs_modulus: missing required key"});
  expect_override_error(kHead, {"integrator.atol={position = 0}"},
                        {"--set integrator.atol: integrator.atol.position: must be > 0"});
}

// ---------------------------------------------------------------------------------------------
// Files

TEST(CaseFileRead, MissingFileNamesTheFile) {
  const std::string path = testing::TempDir() + "/no_such_case.toml";
  try {
    read_case_file(path);
    FAIL() << "no CaseError";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(CaseFileRead, ReadsAFileAndNamesItInErrors) {
  const std::string path = testing::TempDir() + "/fiberdem_case_file_test.toml";
  {
    std::ofstream out(path);
    out << kHead << "[output]\nvtk = 3\n";
  }
  try {
    read_case_file(path);
    FAIL() << "no CaseError";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":8: output.vtk"), std::string::npos) << e.what();
  }
  const CaseSpec c = read_case_file(path, {"output.vtk=false"});
  EXPECT_EQ(c.source, path);
  EXPECT_FALSE(c.output.vtk);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace fiberdem
