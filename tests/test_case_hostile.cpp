// Hostile case input (README, Hostile input and sanitizers): malformed TOML, NaN and infinite
// values for every numeric key, counts whose model cannot fit in memory, absurd time steps and
// sample counts, unknown keys. Every error is a CaseError naming the file, the line (or the
// --set override), the key and the problem; each test below fails if its check is removed.
#include "analysis/csv_table.hpp"
#include "app/case_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

namespace fiberdem {
namespace {

const std::string kFile = "hostile/case.toml";

/// The message of the CaseError that parsing throws, or "" when it throws none (any other
/// exception fails the test: hostile input gets a CaseError, nothing else).
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_case(text, kFile, overrides);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

/// Every numeric key of the vocabulary that a scene (fibers, spheres, planes, cylinders, loads)
/// may have, one per line, values valid.
const std::string kScene = R"([run]
duration = 1.0
output_interval = 0.01
seed = 3
gravity = [0.0, 0.0, -9.81]
global_damping = 0.5
energy_tolerance = 0.5
checkpoint_interval = 60.0

[integrator]
method = "imex"
rtol = 1e-5
dt = 1e-4
safety = 0.5
max_step = 1e-3
order = 2
contact_fraction = 0.02

[integrator.atol]
position = 1e-9
orientation = 1e-6
velocity = 1e-6
angular_velocity = 1e-3

[materials.resin]
density = 1200.0
youngs_modulus = 1e9
poisson_ratio = 0.3
restitution = 0.5
friction = 0.3
bond_modulus = 2e9
bond_damping = 0.1

[[fibers]]
material = "resin"
radius = 1e-3
start = [0.0, 0.0, 0.01]
end = [0.05, 0.0, 0.01]
elements = 5
velocity = [0.0, 0.0, -0.1]

[[spheres]]
material = "resin"
radius = 0.01
position = [0.0, 0.0, 0.05]
velocity = [0.0, 0.0, -0.4]
angular_velocity = [0.0, 1.0, 0.0]

[[planes]]
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "resin"
mass = 0.5

[[cylinders]]
name = "wall"
point = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 0.1
material = "resin"

[[loads]]
fiber = 0
force = [0.0, 0.0, -1e-3]
moment = [0.0, 1e-6, 0.0]
ramp = 0.1
)";

/// The numeric keys of an impact case ([packing], [bed], [impact]).
const std::string kBed = R"([run]
duration = 4e-3
output_interval = 5e-6

[materials.resin]
density = 1180.0
youngs_modulus = 1e8

[materials.steel]
density = 7850.0
youngs_modulus = 2.1e11

[packing]
container_radius = 0.022
height = 0.07
aspect_ratio = 7.0
fiber_diameter = 2e-3
count = 300
elements_per_fiber = 4
material = "resin"
wall_material = "steel"
plate_mass = 0.1
max_overlap = 0.1
settle_damping = 30.0
max_time = 2.0
check_interval = 1e-3
rest_kinetic_fraction = 1e-4
rest_force_tolerance = 0.01
contact_fraction = 0.05

[bed]
file = "packing.json"

[impact]
ball_diameter = 0.04
ball_speed = 0.4
ball_gap = 1e-4
ball_material = "steel"
layers = 20
)";

/// A numeric line of a base case: its dotted key and where its value is.
struct NumericLine {
  int line = 0;  ///< from 1
  std::string key;
  bool vector = false;
  bool integer = false;
};

/// The numeric `key = value` lines of text, with their dotted keys ([[x]] tables are element 0:
/// the bases have one of each).
// (No <regex>: GCC 12 warns in it under ASan, and the sanitizer build treats warnings as errors.)
std::vector<NumericLine> numeric_lines(const std::string& text) {
  std::vector<NumericLine> out;
  std::string prefix;
  std::istringstream in(text);
  int n = 0;
  for (std::string l; std::getline(in, l);) {
    ++n;
    if (l.starts_with("[[")) {
      prefix = l.substr(2, l.find("]]") - 2) + ".0";
    } else if (l.starts_with("[")) {
      prefix = l.substr(1, l.find(']') - 1);
    } else if (const std::size_t eq = l.find(" = "); eq != std::string::npos) {
      const std::string key = l.substr(0, eq), value = l.substr(eq + 3);
      const bool vector = value.starts_with("[");
      const bool number = value.find_first_not_of("0123456789.e+-") == std::string::npos;
      if (vector || number)
        out.push_back({n, prefix + "." + key, vector,
                       number && value.find_first_of(".e") == std::string::npos});
    }
  }
  return out;
}

/// text with the value on line `line` replaced: a scalar by `value`, a vector's element 1.
std::string replace_value(const std::string& text, const NumericLine& at,
                          const std::string& value) {
  std::istringstream in(text);
  std::string out;
  int n = 0;
  for (std::string l; std::getline(in, l);) {
    if (++n == at.line) {
      const std::size_t eq = l.find(" = ");
      if (at.vector) {
        l = l.substr(0, eq) + " = [0.0, " + value + ", 1.0]";
      } else {
        l = l.substr(0, eq + 3) + value;
      }
    }
    out += l + "\n";
  }
  return out;
}

/// The line of key in a base.
int line_of(const std::string& base, const std::string& key) {
  for (const NumericLine& at : numeric_lines(base))
    if (at.key == key) return at.line;
  ADD_FAILURE() << "no " << key;
  return 0;
}

// ---------------------------------------------------------------------------------------------
// Malformed TOML

TEST(CaseHostile, MalformedTomlIsASyntaxErrorAtItsLine) {
  const std::vector<std::pair<std::string, int>> texts = {
      {"[run]\nduration = 1\n[run\n", 3},
      {"[run]\nduration = 1.0.0\n", 2},
      {"[run]\nduration = 1\nduration = 2\n", 3},  // a key defined twice
      {"[run]\nduration = \"open string\n", 2},
      {"[run]\nduration = [1, 2\n", 2},
      {std::string("[run]\nduration = 1\n\xff\xfe = 2\n"), 0},  // not UTF-8 (toml++: line 2)
      {"[run]\nduration = 1\nx = " + std::string(300, '[') + std::string(300, ']') + "\n", 3},
  };
  for (const auto& [text, line] : texts) {
    const std::string message = error_of(text);
    const std::string where = line > 0 ? kFile + ":" + std::to_string(line) : kFile + ":";
    EXPECT_TRUE(contains(message, where)) << text << "\n-> " << message;
    EXPECT_TRUE(contains(message, ": syntax error: ")) << text << "\n-> " << message;
  }
}

// toml++ 3.3.0 reaches __builtin_unreachable (undefined behaviour) when it tests some non-ASCII
// characters for Unicode whitespace (marzer/tomlplusplus#190, #295): the reader refuses them
// where toml++ would test them, before it parses.
TEST(CaseHostile, NonAsciiWhereTomlppWouldMisbehaveIsASyntaxError) {
  const std::string outside = "a non-ASCII character outside a string or comment";
  EXPECT_EQ(error_of("\xcc\xaa"), kFile + ":1: syntax error: " + outside);  // #295
  EXPECT_EQ(error_of("[run]\nduration = 1\nx = 0\xcc\x9d\n"),
            kFile + ":3: syntax error: " + outside);
  EXPECT_EQ(error_of("[run]\nduration = 1\n\xc2\xa7 = 1\n"),
            kFile + ":3: syntax error: " + outside);
  // A quote inside a bare token opens no string: toml++ reads on, testing each character.
  EXPECT_EQ(error_of("[run]\nduration = -\"\xce\x8c\"\n"), kFile + ":2: syntax error: " + outside);
  EXPECT_EQ(error_of("[run]\nduration = 1'\xce\x8c'\n"), kFile + ":2: syntax error: " + outside);
  const std::string backslash = "a non-ASCII character after a backslash in a multi-line string";
  EXPECT_EQ(error_of("s = \"\"\"\\\n\xc2\xa7\"\"\"\n"),
            kFile + ":2: syntax error: " + backslash);  // #190
  EXPECT_EQ(error_of("s = \"\"\"\\ \t\xc2\xa7\"\"\"\n"), kFile + ":1: syntax error: " + backslash);
  EXPECT_EQ(error_of("s = \"\"\"a\\\xc3\xa4\"\"\"\n"), kFile + ":1: syntax error: " + backslash);
  // From an override: not TOML, so the value is taken as a string.
  const std::string set = error_of("[run]\nduration = 1\n", {"run.duration=0\xcc\xaa"});
  EXPECT_EQ(set, kFile + ": --set run.duration: expected a number, got a string");
}

// Control characters are refused wherever they are (a NUL in a table header made toml++ assert).
TEST(CaseHostile, ControlCharactersAreASyntaxError) {
  const std::string problem =
      "a control character (TOML allows only tab, line feed and carriage return unescaped)";
  EXPECT_EQ(error_of(std::string("[run]\nduration = 1\n[\0\0tegrator]\n", 32)),
            kFile + ":3: syntax error: " + problem);
  EXPECT_EQ(error_of("[run]\nduration = 1 # \x01\n"), kFile + ":2: syntax error: " + problem);
  EXPECT_EQ(error_of("[run]\nduration = 1\n[output]\ndir = \"a\x7f\"\n"),
            kFile + ":4: syntax error: " + problem);
  EXPECT_EQ(error_of("[run]\r\nduration = 1\t# tab and CRLF are fine\r\n"), "");
}

// toml++ 3.3 takes as a precondition that a table header starts with a key character or a quote
// (an assertion, or an optimiser assumption): the reader refuses other headers before it parses.
TEST(CaseHostile, ATableHeaderWithoutAKeyIsASyntaxError) {
  const std::string problem =
      "a table header that does not start with a key (letters, digits, _ and -, or a quoted key)";
  EXPECT_EQ(error_of("[`run]\nduration = 1\n"), kFile + ":1: syntax error: " + problem);
  EXPECT_EQ(error_of("[\nrun]\nduration = 1\n"), kFile + ":1: syntax error: " + problem);
  EXPECT_EQ(error_of("[run]\nduration = 1\n  [[ =fibers]]\n"),
            kFile + ":3: syntax error: " + problem);
  // Arrays that open lines of a value are not headers; quoted and spaced headers are fine.
  const std::string nested = error_of("[run]\nduration = 1\ngravity = [\n  [1.0, 2.0],\n]\n");
  EXPECT_TRUE(contains(nested, "run.gravity: expected an array of 3 numbers")) << nested;
  EXPECT_EQ(error_of("[ \"run\" ]\nduration = 1\n[ output ]\ndir = \"a [b]\"\n"), "");
}

TEST(CaseHostile, NonAsciiInCommentsAndStringsIsFine) {
  const std::string text =
      "# W\xc3\xa4hrend (Pa\xcc\x88htz), \xc2\xb5s \xe3\x80\x80\n[run] # \xc2\xa7\nduration = 1.0 "
      "# \xcc\xaa\n"
      "[materials.\"r\xc3\xa9sine\"]\ndensity = 1200\nyoungs_modulus = 1e9\n"
      "[output]\ndir = \"out/\xc3\xa9t\xc3\xa9 \\\"\xc2\xa7\\\" \xef\xbb\xbf\" # \"\xc2\xa7\n"
      "[[fibers]]\nmaterial = 'r\xc3\xa9sine'\nradius = 1e-3\nstart = [0, 0, 0]\n"
      "end = [1, 0, 0]\nelements = 2\nclamp = \"\"\"none\"\"\"\n# '''\xc2\xa7\n"
      "[[spheres]]\nmaterial = '''r\xc3\xa9sine'''\nradius = 1e-3\nposition = [0, 0, 1]\n";
  EXPECT_EQ(error_of(text), "");
  EXPECT_EQ(parse_case(text, kFile).output.dir, "out/\xc3\xa9t\xc3\xa9 \"\xc2\xa7\" \xef\xbb\xbf");
  EXPECT_EQ(error_of("\xef\xbb\xbf[run]\nduration = 1\n"), "");  // a byte-order mark
  EXPECT_EQ(error_of("[run]\nduration = 1\n", {"output.dir=out/\xc3\xa9t\xc3\xa9"}), "");
}

TEST(CaseHostile, TruncatedFileIsAnError) {
  const std::string whole = kScene;
  // Cut in a value, in a table header, in a vector, in a string.
  for (std::size_t cut : {whole.find("duration = 1.0") + 10, whole.find("[[spheres]]") + 5,
                          whole.find("[0.0, 0.0, -9.81]") + 6, whole.find("\"imex\"") + 3}) {
    const std::string text = whole.substr(0, cut);
    try {
      parse_case(text, kFile);
    } catch (const CaseError& e) {
      EXPECT_TRUE(contains(e.what(), kFile + ":")) << e.what();
      continue;
    }
    // A cut that happens to leave a complete, valid case is fine, but not for these cuts: each
    // leaves a required key missing or a value incomplete.
    ADD_FAILURE() << "no CaseError for the first " << cut << " characters";
  }
}

// ---------------------------------------------------------------------------------------------
// NaN and infinities: TOML has `nan`, `inf`, `+inf`, `-inf`

TEST(CaseHostile, BasesAreValidAndCoverTheNumericKeys) {
  EXPECT_EQ(error_of(kScene), "");
  EXPECT_EQ(error_of(kBed), "");
  // 7 run, 10 integrator, 7 material, 5 fiber, 4 sphere, 3 plane, 3 cylinder, 4 load; 2 run,
  // 4 material, 14 packing, 4 impact.
  EXPECT_EQ(numeric_lines(kScene).size(), 43u);
  EXPECT_EQ(numeric_lines(kBed).size(), 24u);
}

TEST(CaseHostile, NanAndInfinityAreRejectedForEveryNumericKey) {
  int checked = 0;
  for (const std::string* base : {&kScene, &kBed}) {
    for (const NumericLine& at : numeric_lines(*base)) {
      for (const std::string value : {"nan", "+inf", "-inf", "-nan"}) {
        const std::string message = error_of(replace_value(*base, at, value));
        EXPECT_TRUE(contains(message, kFile + ":" + std::to_string(at.line) + ": ")) << message;
        EXPECT_TRUE(contains(message, at.key + ": "))
            << at.key << " = " << value << ": " << message;
        const std::string problem =
            at.integer ? "expected an integer, got a floating-point number"
                       : (at.vector ? "element 1: must be finite" : "must be finite");
        EXPECT_TRUE(contains(message, problem)) << at.key << " = " << value << ": " << message;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 4 * (43 + 24));
}

TEST(CaseHostile, NanFromAnOverrideNamesTheOverride) {
  const std::string message = error_of(kScene, {"materials.resin.density=nan"});
  EXPECT_TRUE(contains(message, kFile + ": --set materials.resin.density: must be finite"))
      << message;
  const std::string vector = error_of(kScene, {"fibers.0.start=[0, inf, 0]"});
  EXPECT_TRUE(contains(vector, "--set fibers.0.start: element 1: must be finite")) << vector;
}

TEST(CaseHostile, HugeDurationOverTinyIntervalIsRefused) {
  // duration / output_interval overflows to infinity: refused as too many samples, not cast to
  // an integer frame count.
  EXPECT_EQ(error_of("[run]\nduration = 1e308\n"), "");
  const std::string message = error_of("[run]\nduration = 1e308\noutput_interval = 1e-300\n");
  EXPECT_TRUE(contains(message, kFile + ":3: run.output_interval: 1e-300 s gives inf output"))
      << message;
}

// ---------------------------------------------------------------------------------------------
// Sizes: a model that cannot fit in physical memory is refused before anything allocates

TEST(CaseHostile, HugePackingCountIsRefusedWithTheMemoryEstimate) {
  std::string text = kBed;
  text.replace(text.find("count = 300"), 11, "count = 2000000000");
  text.replace(text.find("elements_per_fiber = 4"), 22, "elements_per_fiber = 1000");
  const std::string message = error_of(text);
  EXPECT_TRUE(contains(
      message, kFile + ":" + std::to_string(line_of(kBed, "packing.count")) + ": packing.count: "))
      << message;
  EXPECT_TRUE(contains(message, "the model would need about ")) << message;
  EXPECT_TRUE(contains(message, " GiB of memory (")) << message;
  EXPECT_TRUE(contains(message, "2e+12 bodies")) << message;
  EXPECT_TRUE(contains(message, "physical memory")) << message;
}

TEST(CaseHostile, HugeElementsPerFiberNamesThatKey) {
  std::string text = kBed;
  text.replace(text.find("elements_per_fiber = 4"), 22, "elements_per_fiber = 2147483647");
  const std::string message = error_of(text);
  EXPECT_TRUE(contains(message, "packing.elements_per_fiber: the model would need")) << message;
}

TEST(CaseHostile, HugeFiberElementCountIsRefused) {
  const std::string message = error_of(kScene, {"fibers.0.elements=2147483647"});
  EXPECT_TRUE(contains(message, kFile + ": --set fibers.0.elements: the model would need about"))
      << message;
  // In the file: the line of the key.
  std::string text = kScene;
  text.replace(text.find("elements = 5"), 12, "elements = 2147483647");
  EXPECT_TRUE(contains(error_of(text), "fibers.0.elements: the model would need")) << text;
}

TEST(CaseHostile, HugeLayerCountIsRefused) {
  const std::string message = error_of(kBed, {"impact.layers=2147483647"});
  EXPECT_TRUE(contains(message, "--set impact.layers: the model would need")) << message;
}

TEST(CaseHostile, TimeSeriesOfManyFibersAndSamplesIsRefused) {
  // 5e7 samples are allowed, but not with 1000 fibers' tips in every one (TBs of time series).
  std::string text =
      "[run]\nduration = 1.0\noutput_interval = 2e-8\n\n[materials.resin]\n"
      "density = 1200\nyoungs_modulus = 1e9\n";
  for (int i = 0; i < 1000; ++i)
    text += "[[fibers]]\nmaterial = \"resin\"\nradius = 1e-4\nstart = [0, 0, " + std::to_string(i) +
            "]\nend = [1, 0, " + std::to_string(i) + "]\nelements = 1\n";
  const std::string message = error_of(text);
  EXPECT_TRUE(contains(message, kFile + ":3: run.output_interval: the model would need"))
      << message;
}

TEST(CaseHostile, ARealisticLargeBedIsAccepted) {
  std::string text = kBed;
  text.replace(text.find("count = 300"), 11, "count = 20000");
  EXPECT_EQ(error_of(text), "");
}

// ---------------------------------------------------------------------------------------------
// Time steps and sample counts

TEST(CaseHostile, StepsMustBePositive) {
  for (const std::string key : {"dt", "max_step"}) {
    for (const std::string value : {"0", "-1e-3", "-0.0"}) {
      const std::string message = error_of(kScene, {"integrator." + key + "=" + value});
      EXPECT_TRUE(contains(message, "--set integrator." + key + ": must be > 0")) << message;
    }
  }
}

TEST(CaseHostile, StepLongerThanTheRunIsRefused) {
  for (const std::string key : {"dt", "max_step"}) {
    std::string text = kScene;
    const std::string line = key + " = " + (key == "dt" ? "1e-4" : "1e-3");
    const std::size_t at = text.find(line);
    text.replace(at, line.size(), key + " = 2.0");
    const int n = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
    const std::string message = error_of(text);
    EXPECT_TRUE(contains(message, kFile + ":" + std::to_string(n) + ": integrator." + key +
                                      ": 2 s is longer than run.duration = 1 s"))
        << message;
  }
}

TEST(CaseHostile, StepTooSmallToAdvanceTimeIsRefused) {
  for (const std::string key : {"dt", "max_step"}) {
    const std::string message = error_of(kScene, {"integrator." + key + "=1e-300"});
    EXPECT_TRUE(contains(message, "--set integrator." + key +
                                      ": 1e-300 s would take 1e+300 "
                                      "steps over run.duration = 1 s"))
        << message;
  }
  EXPECT_EQ(error_of(kScene, {"integrator.dt=1e-11"}), "");  // 1e11 steps: slow, not absurd
}

TEST(CaseHostile, TooManyOutputSamplesAreRefused) {
  const std::string message = error_of(kScene, {"run.output_interval=1e-9"});
  EXPECT_TRUE(contains(message,
                       "--set run.output_interval: 1e-09 s gives 1e+09 output samples "
                       "over run.duration = 1 s (at most 1e+08"))
      << message;
  EXPECT_EQ(error_of(kScene, {"run.output_interval=1e-6"}), "");  // 1e6 samples: allowed
}

// ---------------------------------------------------------------------------------------------
// Unknown keys and long names

TEST(CaseHostile, UnknownKeyNamesFileLineAndKey) {
  std::string text = kScene;
  text.replace(text.find("friction = 0.3"), 14, "fricton = 0.3");
  const int line = line_of(kScene, "materials.resin.friction");
  EXPECT_EQ(error_of(text), kFile + ":" + std::to_string(line) +
                                ": materials.resin.fricton: unknown key; did you mean 'friction'?");
  const std::string from_set = error_of(kScene, {"run.duraton=2"});
  EXPECT_EQ(from_set, kFile + ": --set run.duraton: unknown key; did you mean 'duration'?");
}

TEST(CaseHostile, LongNamesGetNoSuggestion) {
  // The edit distance costs length x length: names longer than 64 characters are not compared
  // (a 100 kB name would take gigabytes), so the message lists the defined names instead.
  const std::string name(100, 'm');
  const std::string typo = name.substr(0, 99) + "n";
  std::string text = kScene + "\n[materials." + name + "]\ndensity = 1\nyoungs_modulus = 1\n";
  text.replace(text.find("material = \"resin\""), 18, "material = \"" + typo + "\"");
  const std::string message = error_of(text);
  EXPECT_TRUE(contains(message, "fibers.0.material: unknown material '" + typo + "'")) << message;
  EXPECT_FALSE(contains(message, "did you mean")) << message;
  EXPECT_TRUE(contains(message, "defined materials: ")) << message;
}

// ---------------------------------------------------------------------------------------------
// The CSV reader of `fiberdem waves`, from memory

TEST(CsvHostile, ParseNamesTheSourceInErrors) {
  std::istringstream dup("t,a,b,a\n0,1,2,3\n");
  try {
    CsvTable::parse(dup, "mem.csv");
    FAIL() << "no error for a duplicate column";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "mem.csv:1: duplicate column name 'a'");
  }
  std::istringstream ok("# c\nt , x\n0, nan\n1,+inf\n");
  const CsvTable table = CsvTable::parse(ok, "mem.csv");
  EXPECT_EQ(table.file(), "mem.csv");
  EXPECT_EQ(table.rows(), 2u);
}

}  // namespace
}  // namespace fiberdem
