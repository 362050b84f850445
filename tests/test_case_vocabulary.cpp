// One source of truth for the case vocabulary: the keys a table accepts are the keys its reader
// looks up. These tests hold the summary echo (case_json) and the README to that vocabulary, and
// read the echo back as a case (`fiberdem run summary.json` repeats a run).
#include "app/case_file.hpp"
#include "app/spec_json.hpp"

#include <gtest/gtest.h>
#include <toml++/toml.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fiberdem {
namespace {

using nlohmann::json;

// Every table and key of a scene case, each set away from its default.
const std::string kScene = R"([run]
duration = 1e-3
output_interval = 1e-4
seed = 3
gravity = [0, 0, -9.81]
global_damping = 0.1
energy_tolerance = 0.4
checkpoint_interval = 10
max_overlap = 0.5

[integrator]
method = "cvode"
linear_solver = "klu"
rtol = 1e-5
atol = {position = 1e-9, orientation = 1e-6, velocity = 1e-3, angular_velocity = 1.0}
dt = 1e-6
safety = 0.7
max_step = 1e-5
order = 3
contact_fraction = 0.05

[materials.resin]
density = 1200
youngs_modulus = 1e7
poisson_ratio = 0.25
restitution = 0.6
friction = 0.2
bond_modulus = 1e8
bond_damping = 0.01

[[fibers]]
material = "resin"
radius = 5e-4
start = [0, 0, 0.002]
end = [0, 0, 0.012]
elements = 4
clamp = "start"
velocity = [0.1, 0, 0]

[[fibers]]
material = "resin"
radius = 5e-4
start = [0.003, 0, 0.002]
end = [0.003, 0, 0.012]
elements = 3

[[spheres]]
material = "resin"
radius = 1e-3
position = [0, 0.004, 0.005]
velocity = [0, -1, 0]
angular_velocity = [0, 0, 2]
fixed = false

[[planes]]
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "resin"
mass = 0.01

[[cylinders]]
name = "wall"
point = [0, 0, 0]
axis = [0, 0, 1]
radius = 0.02
material = "resin"

[[loads]]
fiber = 0
at = "end"
force = [1e-3, 0, 0]
moment = [0, 0, 1e-6]
ramp = 1e-4

[output]
dir = "out/vocabulary"
vtk = true
)";

// Every key of [packing] and [impact].
const std::string kImpact = R"([run]
duration = 1e-3

[materials.steel]
density = 7800
youngs_modulus = 2e11

[materials.resin]
density = 1200
youngs_modulus = 1e7
bond_modulus = 1e7

[packing]
container_radius = 0.01
height = 0.03
aspect_ratio = 7
fiber_diameter = 1e-3
count = 40
elements_per_fiber = 4
material = "resin"
wall_material = "steel"
plate_mass = 0.002
max_overlap = 0.1
settle_damping = 5
max_time = 1
check_interval = 2e-3
rest_kinetic_fraction = 1e-3
rest_force_tolerance = 0.05
contact_fraction = 0.1

[impact]
ball_material = "steel"
ball_diameter = 0.01
ball_speed = 0.3
ball_gap = 2e-4
layers = 8
)";

// [bed] in place of [packing].
const std::string kBed = R"([run]
duration = 1e-3

[materials.steel]
density = 7800
youngs_modulus = 2e11

[bed]
file = "packings/some_bed.json"

[impact]
ball_material = "steel"
)";

const std::string kFile = "vocabulary.toml";

/// The echo's value at a dotted key (array elements by index), or null when it has none.
const json* at_key(const json& echo, const std::string& dotted) {
  const json* node = &echo;
  std::istringstream in(dotted);
  for (std::string segment; std::getline(in, segment, '.');) {
    if (node->is_array()) {
      const std::size_t i = std::stoul(segment);
      if (i >= node->size()) return nullptr;
      node = &(*node)[i];
    } else if (node->is_object() && node->contains(segment)) {
      node = &(*node)[segment];
    } else {
      return nullptr;
    }
  }
  return node;
}

std::vector<std::string> keys_read(const std::string& text) {
  std::vector<std::string> keys;
  parse_case(text, kFile, {}, &keys);
  return keys;
}

/// The three cases by index (so that a failure prints the name, not the whole text).
class CaseVocabulary : public testing::TestWithParam<int> {
 protected:
  static const std::string& text() {
    static const std::string* texts[] = {&kScene, &kImpact, &kBed};
    return *texts[GetParam()];
  }
};

std::string case_name(const testing::TestParamInfo<int>& param) {
  const char* names[] = {"Scene", "Impact", "Bed"};
  return names[param.index];
}

INSTANTIATE_TEST_SUITE_P(Cases, CaseVocabulary, testing::Range(0, 3), case_name);

// The reader is the vocabulary: every key it looked up is in the echo (null where derived at
// run time), so a key added to a reader and forgotten in case_json fails here. Optional
// top-level tables the case lacks ([bed] in a packing case) are the only exception.
TEST_P(CaseVocabulary, EchoHasEveryKeyTheReaderReads) {
  const CaseSpec spec = parse_case(text(), kFile);
  const json echo = case_json(spec);
  const toml::table document = toml::parse(text());
  const std::vector<std::string> keys = keys_read(text());
  ASSERT_GT(keys.size(), 10u);
  for (const std::string& key : keys) {
    if (key.find('.') == std::string::npos && !document.contains(key)) continue;
    EXPECT_NE(at_key(echo, key), nullptr) << key << " is read but not echoed";
  }
}

/// Writes echo as the "inputs" of a summary-like file, reads that file as a case and expects
/// the same echo back (the source aside: it names the file read).
void expect_reads_back(const json& echo, const std::string& what) {
  const auto file = std::filesystem::path(testing::TempDir()) /
                    ("fiberdem_vocabulary_" + std::to_string(getpid()) + ".json");
  std::ofstream(file) << json{{"inputs", echo}, {"metrics", {{"anything", 1}}}}.dump(2);
  json again = case_json(read_case_file(file.string()));
  std::filesystem::remove(file);
  json expected = echo;
  expected.erase("source");
  again.erase("source");
  EXPECT_EQ(again, expected) << what << "\n" << json::diff(expected, again).dump(2);
}

// The echo read back as a case gives the same case: nothing is lost or renamed on the way.
TEST_P(CaseVocabulary, EchoReadBackIsTheSameCase) {
  expect_reads_back(case_json(parse_case(text(), kFile)), kFile);
}

// Each key that a reader accepts is documented in the README's Case files section.
TEST(CaseVocabularyReadme, DocumentsEveryKey) {
  std::ifstream in(std::string(FIBERDEM_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in);
  std::stringstream text;
  text << in.rdbuf();
  const std::string readme = text.str();
  const std::size_t begin = readme.find("\n## Case files");
  const std::size_t end = readme.find("\n## ", begin + 1);
  ASSERT_NE(begin, std::string::npos);
  const std::string section = readme.substr(begin, end - begin);
  const auto word_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  };
  const auto has_word = [&](const std::string& word) {
    for (std::size_t at = section.find(word); at != std::string::npos;
         at = section.find(word, at + 1)) {
      const bool before = at > 0 && word_char(section[at - 1]);
      const bool after = at + word.size() < section.size() && word_char(section[at + word.size()]);
      if (!before && !after) return true;
    }
    return false;
  };
  for (const std::string& text_case : {kScene, kImpact, kBed}) {
    for (const std::string& key : keys_read(text_case)) {
      const std::string name = key.substr(key.rfind('.') + 1);
      if (key.starts_with("materials.") && key.find('.', 10) == std::string::npos) continue;
      if (std::isdigit(static_cast<unsigned char>(name[0]))) continue;  // an array element
      EXPECT_TRUE(has_word(name)) << key << " is read but not in README, Case files";
    }
  }
}

// Every shipped case reads back from its own echo.
TEST(CaseVocabularyShipped, EveryShippedCaseReadsBackFromItsEcho) {
  const std::filesystem::path cases = std::filesystem::path(FIBERDEM_SOURCE_DIR) / "cases";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(cases)) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    if (text.str().find("[sweep]") != std::string::npos) continue;  // a sweep, not a case
    ++count;
    expect_reads_back(case_json(read_case_file(entry.path().string())), entry.path());
  }
  EXPECT_GE(count, 5);
}

std::string error_of(const std::string& text) {
  try {
    parse_case(text, kFile);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

// A missing required key that is misspelt gets the misspelling's line and a suggestion, not
// "missing required key".
TEST(CaseVocabularyErrors, MisspeltRequiredKeyIsNamedWhereWritten) {
  EXPECT_EQ(error_of("[run]\ndurration = 1\n"),
            kFile + ":2: run.durration: unknown key; did you mean 'duration'?");
  EXPECT_EQ(error_of("[run]\nseed = 1\n"), kFile + ":1: run.duration: missing required key");
}

// An unknown key is still refused when another key of the table is also bad, whichever the
// reader meets first, and the list of valid keys comes from the reader.
TEST(CaseVocabularyErrors, UnknownKeyListsWhatTheReaderReads) {
  const std::string message = error_of("[run]\nduration = 1\n[output]\ncolour = 1\n");
  EXPECT_EQ(message, kFile + ":4: output.colour: unknown key; valid keys are: dir, vtk");
}

std::string json_error_of(const std::string& content) {
  const auto file = std::filesystem::path(testing::TempDir()) /
                    ("fiberdem_bad_" + std::to_string(getpid()) + ".json");
  std::ofstream(file) << content;
  std::string message;
  try {
    read_case_file(file.string());
  } catch (const CaseError& e) {
    message = e.what();
  }
  std::filesystem::remove(file);
  const std::string prefix = file.string() + ": ";
  return message.starts_with(prefix) ? message.substr(prefix.size()) : "(no prefix) " + message;
}

TEST(CaseVocabularyErrors, JsonCaseErrorsNameTheFileAndTheKey) {
  EXPECT_TRUE(json_error_of("{\"inputs\": ").starts_with("not valid JSON: "));
  EXPECT_TRUE(json_error_of("{\"metrics\": {}}").starts_with("inputs: missing;"));
  EXPECT_EQ(json_error_of(R"({"inputs": {"run": {"duration": -1}}})"),
            "run.duration: must be > 0 (got -1)");
  EXPECT_EQ(json_error_of(R"({"inputs": {"run": {"duration": 1, "colour": 2}}})"),
            "run.colour: unknown key; valid keys are: duration, output_interval, seed, gravity, "
            "global_damping, energy_tolerance, checkpoint_interval, max_overlap");
}

}  // namespace
}  // namespace fiberdem
