// The batch manifest (issue 24): every malformed line is a one-line error naming the file and
// the line; a good one gives items with paths made absolute against the manifest's folder.
#include "batch/manifest.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/test_support.h"

namespace fs = std::filesystem;

namespace texture::batch {
namespace {

class Manifest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::temp_dir(std::string("batch_manifest_") +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::ofstream(dir_ / "cow.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    std::ofstream(dir_ / "vase.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    fs::create_directories(dir_ / "sub");
    std::ofstream(dir_ / "sub" / "fast.json") << R"({"guide": {"num_inference_steps": 5}})";
  }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  // The message of the ManifestError `text` raises (empty when it loads).
  std::string error_of(const std::string& name, const std::string& text) {
    const fs::path p = write(name, text);
    try {
      load_batch_manifest(p.string());
    } catch (const ManifestError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

const char* const kGood = R"({"mesh": "cow.off", "prompt": "a cow", "seed": 1})";

struct BadCase {
  const char* name;
  const char* second_line;  // after one good line
  const char* expected;     // in the message
};

TEST_F(Manifest, EveryMalformedLineNamesFileLineAndProblem) {
  const BadCase cases[] = {
      {"bad_json", R"({"mesh": "vase.obj", "prompt": )", "bad JSON"},
      {"not_object", R"(["vase.obj"])", "must be a JSON object"},
      {"missing_mesh", R"({"prompt": "a vase"})", "missing field 'mesh'"},
      {"missing_prompt", R"({"mesh": "vase.obj"})", "missing field 'prompt'"},
      {"empty_prompt", R"({"mesh": "vase.obj", "prompt": ""})", "'prompt' is empty"},
      {"missing_mesh_file", R"({"mesh": "nothere.obj", "prompt": "x"})", "nothere.obj not found"},
      {"duplicate_id", R"({"mesh": "vase.obj", "prompt": "x", "id": "cow"})", "duplicate id 'cow' (line 1"},
      {"duplicate_default_id", R"({"mesh": "cow.off", "prompt": "x"})", "duplicate id 'cow'"},
      {"unknown_key", R"({"mesh": "vase.obj", "prompt": "x", "sede": 3})", "unknown key 'sede'"},
      {"seed_type", R"({"mesh": "vase.obj", "prompt": "x", "seed": "3"})", "'seed' must be an integer"},
      {"seed_negative", R"({"mesh": "vase.obj", "prompt": "x", "seed": -1})", "must not be negative"},
      {"bad_id", R"({"mesh": "vase.obj", "prompt": "x", "id": "../up"})", "id '../up' must be"},
      {"bad_views", R"({"mesh": "vase.obj", "prompt": "x", "views": "0,60"})", "'views'"},
      {"bad_config_key", R"({"mesh": "vase.obj", "prompt": "x", "config": {"guide": {"stpes": 3}}})", "'config'"},
      {"bad_config_file", R"({"mesh": "vase.obj", "prompt": "x", "config": "none.json"})", "none.json not found"},
      {"missing_concept", R"({"mesh": "vase.obj", "prompt": "x", "concept": "nope"})", "concept folder"},
      {"fast_type", R"({"mesh": "vase.obj", "prompt": "x", "fast": 1})", "'fast' must be true or false"},
  };
  for (const BadCase& c : cases) {
    const std::string name = std::string(c.name) + ".jsonl";
    const std::string message = error_of(name, std::string(kGood) + "\n\n" + c.second_line + "\n");
    EXPECT_EQ(message.rfind((dir_ / name).string() + ":3: ", 0), 0u) << c.name << ": " << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << c.name << ": " << message;
  }
}

TEST_F(Manifest, MalformedCsvLinesAndHeaders) {
  const BadCase cases[] = {
      {"unknown_column", nullptr, "unknown column 'colour'"},
      {"field_count", "vase.obj,a vase", "2 fields, the header has 3"},
      {"unterminated", "vase.obj,\"a vase,3", "unterminated quote"},
      {"seed_text", "vase.obj,a vase,three", "'seed' must be an integer, not 'three'"},
      {"missing_mesh_file", "gone.ply,a vase,3", "gone.ply not found"},
  };
  for (const BadCase& c : cases) {
    const std::string name = std::string(c.name) + ".csv";
    const std::string text = c.second_line ? std::string("mesh,prompt,seed\ncow.off,a cow,1\n") + c.second_line + "\n"
                                           : std::string("mesh,prompt,colour\n");
    const std::string message = error_of(name, text);
    const std::string line = c.second_line ? ":3: " : ":1: ";
    EXPECT_EQ(message.rfind((dir_ / name).string() + line, 0), 0u) << c.name << ": " << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << c.name << ": " << message;
  }
}

TEST_F(Manifest, EmptyOrMissingManifestIsAnError) {
  EXPECT_NE(error_of("empty.jsonl", "\n\n").find("has no items"), std::string::npos);
  EXPECT_THROW(load_batch_manifest((dir_ / "absent.jsonl").string()), ManifestError);
}

TEST_F(Manifest, JsonLinesItemsResolveAgainstTheManifestFolder) {
  fs::create_directories(dir_ / "lists");
  std::ofstream(dir_ / "lists" / "m.jsonl")
      << R"({"mesh": "../cow.off", "prompt": "a cow", "seed": 7, "views": "0,60,1.5;180,60,1.5"})"
      << "\n"
      << R"({"id": "v2", "mesh": "../vase.obj", "prompt": "a vase", "negative_prompt": "blurry",)"
      << R"( "config": "../sub/fast.json", "fast": false})"
      << "\n"
      << R"({"mesh": "../vase.obj", "prompt": "a vase", "config": {"atlas": {"texture_size": 128}}})"
      << "\n";
  const BatchManifest m = load_batch_manifest((dir_ / "lists" / "m.jsonl").string());
  ASSERT_EQ(m.items.size(), 3u);
  EXPECT_EQ(m.items[0].id, "cow");
  EXPECT_EQ(fs::path(m.items[0].mesh), (dir_ / "cow.off").lexically_normal());
  EXPECT_EQ(m.items[0].seed.value_or(-1), 7);
  EXPECT_EQ(m.items[0].views.value_or(""), "0,60,1.5;180,60,1.5");
  EXPECT_EQ(m.items[1].id, "v2");
  EXPECT_EQ(m.items[1].negative_prompt.value_or(""), "blurry");
  EXPECT_EQ(m.items[1].config["guide"]["num_inference_steps"], 5);  // the file, read in
  EXPECT_FALSE(m.items[1].seed);
  EXPECT_EQ(m.items[2].id, "vase");
  EXPECT_EQ(m.items[2].config["atlas"]["texture_size"], 128);
  EXPECT_EQ(m.items[2].line, 3);
}

TEST_F(Manifest, CsvWithQuotedFieldsAndEmptyCells) {
  const fs::path p = write("m.csv",
                           "id,mesh,prompt,seed,config\n"
                           "a,cow.off,\"a cow, \"\"spotted\"\"\",3,\n"
                           "b,vase.obj,a vase,,\"{\"\"guide\"\": {\"\"num_inference_steps\"\": 4}}\"\r\n");
  const BatchManifest m = load_batch_manifest(p.string());
  ASSERT_EQ(m.items.size(), 2u);
  EXPECT_EQ(m.items[0].prompt, "a cow, \"spotted\"");
  EXPECT_EQ(m.items[0].seed.value_or(-1), 3);
  EXPECT_TRUE(m.items[0].config.is_null());
  EXPECT_FALSE(m.items[1].seed);
  EXPECT_EQ(m.items[1].config["guide"]["num_inference_steps"], 4);
}

}  // namespace
}  // namespace texture::batch
