// Random mutants of the shipped scenes through the strict reader and
// admission: each must return (no throw, no crash, no hang), a refusal names
// a field and a reason, an admission has finite needs within the limits. The
// engine never runs. SEGFILL_FUZZ_SECONDS=N runs for N s instead of the
// default bound (about 20 s or 3,000 mutants); SEGFILL_FUZZ_DUMP=FILE writes
// each mutant there before it is tried, so that a crash leaves it behind.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "admission.h"
#include "scene_io.h"

namespace segfill {
namespace {

using google::protobuf::ListValue;
using google::protobuf::Struct;
using google::protobuf::Value;

struct Seed {
  std::string name;
  std::string text;
  Value tree;
};

std::vector<Seed> ShippedScenes() {
  std::vector<Seed> seeds;
  std::vector<std::filesystem::path> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(SEGFILL_SOURCE_DIR) + "/scenes")) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    Seed seed{file.filename().string(), text.str(), {}};
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(seed.text, &seed.tree).ok()) << file;
    seeds.push_back(std::move(seed));
  }
  return seeds;
}

// JSON text of a Value, keys sorted (a Struct's map order is unspecified).
void Write(const Value& v, std::string* out) {
  switch (v.kind_case()) {
    case Value::kNumberValue: {
      char text[32];
      std::snprintf(text, sizeof text, "%.17g", v.number_value());
      *out += text;
      return;
    }
    case Value::kStringValue: {
      *out += '"';
      for (const char c : v.string_value()) {
        if (c == '"' || c == '\\') {
          *out += '\\';
          *out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
          char text[8];
          std::snprintf(text, sizeof text, "\\u%04x", c);
          *out += text;
        } else {
          *out += c;
        }
      }
      *out += '"';
      return;
    }
    case Value::kBoolValue:
      *out += v.bool_value() ? "true" : "false";
      return;
    case Value::kStructValue: {
      std::vector<std::string> keys;
      for (const auto& [key, child] : v.struct_value().fields()) keys.push_back(key);
      std::sort(keys.begin(), keys.end());
      *out += '{';
      for (size_t k = 0; k < keys.size(); ++k) {
        if (k) *out += ", ";
        Value key;
        key.set_string_value(keys[k]);
        Write(key, out);
        *out += ": ";
        Write(v.struct_value().fields().at(keys[k]), out);
      }
      *out += '}';
      return;
    }
    case Value::kListValue: {
      *out += '[';
      for (int k = 0; k < v.list_value().values_size(); ++k) {
        if (k) *out += ", ";
        Write(v.list_value().values(k), out);
      }
      *out += ']';
      return;
    }
    default:
      *out += "null";
      return;
  }
}

std::string ToJson(const Value& v) {
  std::string out;
  Write(v, &out);
  return out;
}

// Every node of the tree in a fixed order (keys sorted), the root first.
void Collect(Value* v, std::vector<Value*>* nodes) {
  nodes->push_back(v);
  if (v->kind_case() == Value::kStructValue) {
    std::vector<std::string> keys;
    for (const auto& [key, child] : v->struct_value().fields()) keys.push_back(key);
    std::sort(keys.begin(), keys.end());
    for (const auto& key : keys)
      Collect(&(*v->mutable_struct_value()->mutable_fields())[key], nodes);
  } else if (v->kind_case() == Value::kListValue) {
    for (auto& child : *v->mutable_list_value()->mutable_values()) Collect(&child, nodes);
  }
}

Value Number(double x) {
  Value v;
  v.set_number_value(x);
  return v;
}

Value String(const std::string& s) {
  Value v;
  v.set_string_value(s);
  return v;
}

class Mutator {
 public:
  explicit Mutator(uint64_t seed) : rng_(seed) {}

  size_t Below(size_t n) { return n == 0 ? 0 : static_cast<size_t>(rng_() % n); }
  bool OneIn(size_t n) { return Below(n) == 0; }
  template <typename T>
  const T& Pick(const std::vector<T>& items) {
    return items[Below(items.size())];
  }

  double SpecialNumber() {
    static const std::vector<double> kNumbers = {0.0,
                                                 -1.0,
                                                 1e300,
                                                 -1e300,
                                                 1e-300,
                                                 2147483648.0,
                                                 1e19,
                                                 0.5,
                                                 1.5,
                                                 -0.5,
                                                 1e-9,
                                                 1e9,
                                                 1e-15,
                                                 1e15,
                                                 -0.0,
                                                 4294967296.0,
                                                 9007199254740993.0,
                                                 65536.0,
                                                 1e-310,
                                                 0.45,
                                                 0.4500001,
                                                 1000.0,
                                                 1000.0001,
                                                 10000.0001,
                                                 2.0,
                                                 7.0,
                                                 100.0,
                                                 1e6};
    return Pick(kNumbers);
  }

  Value AnyValue(int depth = 0) {
    Value v;
    switch (Below(depth > 1 ? 5 : 7)) {
      case 0:
        v.set_number_value(SpecialNumber());
        break;
      case 1:
        v.set_string_value(Pick(std::vector<std::string>{
            "", "x", "0.5", "12", "-1", "true", "NaN", "Infinity", "glass_beads", "acryl",
            "ROLLING_EPSD", "ACCURACY_FINE", "NORMALIZATION_TOTAL", "NORMALIZATION_MAGIC",
            std::string(70000, 'n'), "\xff\xfe", "18446744073709551616"}));
        break;
      case 2:
        v.set_bool_value(OneIn(2));
        break;
      case 3:
        v.set_null_value(google::protobuf::NULL_VALUE);
        break;
      case 4:
        v.mutable_struct_value();
        break;
      case 5:
        for (size_t k = Below(3); k > 0; --k)
          *v.mutable_list_value()->add_values() = AnyValue(depth + 1);
        break;
      default:
        (*v.mutable_struct_value()->mutable_fields())["x"] = AnyValue(depth + 1);
        break;
    }
    return v;
  }

  Value Vec(double scale) {
    Value v;
    auto& f = *v.mutable_struct_value()->mutable_fields();
    for (const char* axis : {"x", "y", "z"})
      f[axis] = Number(scale * (static_cast<double>(Below(1000)) / 1000.0));
    return v;
  }

  // explicit particles: a few in the container, some overlapping, some far out
  Value Particles(const std::string& material) {
    Value v;
    const size_t count = Pick(std::vector<size_t>{1, 2, 5, 50, 400});
    const double scale = Pick(std::vector<double>{0.2, 0.3, 10.0, 9999.0});
    for (size_t k = 0; k < count; ++k) {
      Value p;
      auto& f = *p.mutable_struct_value()->mutable_fields();
      f["position"] = Vec(scale);
      if (OneIn(3)) f["velocity"] = Vec(Pick(std::vector<double>{1.0, 100.0, 1e200}));
      f["diameter"] =
          Number(OneIn(4) ? SpecialNumber() : Pick(std::vector<double>{0.002, 0.008, 0.02, 0.05}));
      f["material"] = String(OneIn(10) ? "unobtainium" : material);
      *v.mutable_list_value()->add_values() = std::move(p);
    }
    return v;
  }

  Value Walls(const std::string& material) {
    Value v;
    for (size_t k = 1 + Below(3); k > 0; --k) {
      Value w;
      auto& f = *w.mutable_struct_value()->mutable_fields();
      if (OneIn(2)) {
        auto& plane = *f["plane"].mutable_struct_value()->mutable_fields();
        plane["point"] = Vec(0.3);
        plane["normal"] = Vec(OneIn(5) ? 0.0 : 1.0);
      } else {
        auto& box = *f["box"].mutable_struct_value()->mutable_fields();
        box["min"] = Vec(0.1);
        box["max"] = Vec(OneIn(5) ? 0.05 : 1.0);
        if (OneIn(2)) box["open_top"].set_bool_value(true);
      }
      f["material"] = String(material);
      *v.mutable_list_value()->add_values() = std::move(w);
    }
    return v;
  }

  // A known field set to a plausible or an extreme value.
  void SetKnownField(Value* root) {
    if (root->kind_case() != Value::kStructValue) return;
    auto& top = *root->mutable_struct_value()->mutable_fields();
    std::string material = "glass_beads", wall = "acryl";
    auto section = [&](const char* name) -> google::protobuf::Map<std::string, Value>& {
      Value& s = top[name];
      if (s.kind_case() != Value::kStructValue) s.mutable_struct_value();
      return *s.mutable_struct_value()->mutable_fields();
    };
    auto number = [&] { return Number(OneIn(2) ? SpecialNumber() : Pick(kPlausible)); };
    switch (Below(16)) {
      case 0:
        top["particles"] = Particles(material);
        if (OneIn(2)) top.erase("chute");
        if (OneIn(2))
          (*section("numerics")["end"].mutable_struct_value()->mutable_fields())["max_time"] =
              number();
        return;
      case 1:
        top["walls"] = Walls(wall);
        return;
      case 2:
        section("numerics")["time_step"] = number();
        return;
      case 3:
        (*section("numerics")["end"].mutable_struct_value()->mutable_fields())["max_time"] =
            number();
        return;
      case 4:
        section("numerics")["accuracy"] = Number(static_cast<double>(Below(5)));
        return;
      case 5:
        section("numerics")["max_initial_overlap"] = number();
        return;
      case 6:
        section("chute")["particle_count"] = Number(Pick(std::vector<double>{
            1, 2, 100, 3000, 30000, 1999999, 2000001, 1e8, 2147483648.0, 9007199254740992.0}));
        return;
      case 7:
        section("chute")["exit_height"] = number();
        return;
      case 8:
        section("output")["snapshot_interval"] = number();
        return;
      case 9:
        section("output")["write_vtk"].set_bool_value(OneIn(2));
        return;
      case 10:
        section("analysis")["x_sections"] =
            Number(Pick(std::vector<double>{1, 8, 9, 10000, 10001, 2147483647}));
        return;
      case 11:
        section("analysis")["z_sections"] =
            Number(Pick(std::vector<double>{1, 8, 10000, 10001, -1}));
        return;
      case 12: {
        Value edges;
        for (size_t k = Pick(std::vector<size_t>{1, 2, 6, 101, 102}); k > 0; --k)
          *edges.mutable_list_value()->add_values() = Number(1e-4 * static_cast<double>(k));
        section("analysis")["class_edges"] = std::move(edges);
        return;
      }
      case 13:
        top["gravity"] = Vec(Pick(std::vector<double>{0.0, 10.0, 1e300}));
        return;
      case 14:
        section("numerics")["seed"] =
            OneIn(2) ? String("18446744073709551615") : Number(static_cast<double>(Below(100)));
        return;
      default:
        section("numerics")["restitution_tolerance"] = number();
        return;
    }
  }

  void MutateTree(Value* root) {
    std::vector<Value*> nodes;
    Collect(root, &nodes);
    Value* node = nodes[Below(nodes.size())];
    switch (Below(12)) {
      case 0:
      case 1: {  // a number: special or scaled
        std::vector<Value*> numbers;
        for (Value* n : nodes)
          if (n->kind_case() == Value::kNumberValue) numbers.push_back(n);
        if (numbers.empty()) return;
        Value* n = Pick(numbers);
        if (OneIn(3)) {
          n->set_number_value(n->number_value() *
                              std::pow(10.0, static_cast<double>(Below(25)) - 12.0));
        } else {
          n->set_number_value(SpecialNumber());
        }
        return;
      }
      case 2:  // a value of another type
        if (node != root) *node = AnyValue();
        return;
      case 3: {  // a key deleted
        std::vector<Value*> structs;
        for (Value* n : nodes)
          if (n->kind_case() == Value::kStructValue && n->struct_value().fields_size() > 0)
            structs.push_back(n);
        if (structs.empty()) return;
        auto& fields = *Pick(structs)->mutable_struct_value()->mutable_fields();
        std::vector<std::string> keys;
        for (const auto& [key, child] : fields) keys.push_back(key);
        std::sort(keys.begin(), keys.end());
        fields.erase(Pick(keys));
        return;
      }
      case 4: {  // an array duplicated, emptied or cut
        std::vector<Value*> lists;
        for (Value* n : nodes)
          if (n->kind_case() == Value::kListValue) lists.push_back(n);
        if (lists.empty()) return;
        auto* values = Pick(lists)->mutable_list_value()->mutable_values();
        switch (Below(3)) {
          case 0: {  // up to 300 copies, at most 4,096 elements
            const int size = values->size();
            const int copies = 1 + static_cast<int>(Below(300));
            for (int copy = 0; copy < copies && values->size() + size <= 4096; ++copy)
              for (int k = 0; k < size; ++k) *values->Add() = values->Get(k);
            break;
          }
          case 1:
            values->Clear();
            break;
          default:
            if (!values->empty()) values->RemoveLast();
            break;
        }
        return;
      }
      case 5: {  // an unknown key: a typo of a known one or a new name
        std::vector<Value*> structs;
        for (Value* n : nodes)
          if (n->kind_case() == Value::kStructValue) structs.push_back(n);
        auto& fields = *Pick(structs)->mutable_struct_value()->mutable_fields();
        std::string key = "colour";
        if (!fields.empty() && OneIn(2)) {
          std::vector<std::string> keys;
          for (const auto& [k, child] : fields) keys.push_back(k);
          std::sort(keys.begin(), keys.end());
          key = Pick(keys);
          key[Below(key.size())] = static_cast<char>('a' + Below(26));
        }
        fields[key] = AnyValue();
        return;
      }
      case 6: {  // nested deep
        const size_t depth = Pick(std::vector<size_t>{2, 63, 65, 2000});
        Value inner = *node;
        for (size_t k = 0; k < depth; ++k) {
          Value outer;
          if (OneIn(2)) {
            *outer.mutable_list_value()->add_values() = std::move(inner);
          } else {
            (*outer.mutable_struct_value()->mutable_fields())["a"] = std::move(inner);
          }
          inner = std::move(outer);
        }
        *node = std::move(inner);
        return;
      }
      default:
        SetKnownField(root);
        return;
    }
  }

  void MutateText(std::string* text) {
    if (text->empty()) return;
    switch (Below(6)) {
      case 0:  // truncated
        text->resize(Below(text->size()));
        return;
      case 1:  // a bit flipped
        (*text)[Below(text->size())] ^= static_cast<char>(1 << Below(8));
        return;
      case 2: {  // a byte that matters to JSON
        static const std::string kBytes = "{}[]\":,.-+eE0 \\'\n\t";
        (*text)[Below(text->size())] = kBytes[Below(kBytes.size())];
        return;
      }
      case 3: {  // a span deleted
        const size_t at = Below(text->size());
        text->erase(at, 1 + Below(40));
        return;
      }
      case 4: {  // a span repeated
        const size_t at = Below(text->size());
        text->insert(at, text->substr(at, 1 + Below(200)));
        return;
      }
      default: {  // nested deep around the whole text
        const size_t depth = Pick(std::vector<size_t>{65, 2000, 100000});
        *text = std::string(depth, '[') + *text + std::string(depth, ']');
        return;
      }
    }
  }

 private:
  std::mt19937_64 rng_;
  const std::vector<double> kPlausible = {1e-6, 1e-5, 0.01, 0.1, 0.3, 1.0, 5.0, 30.0};
};

struct Counts {
  int64_t mutants = 0, parsed = 0, admitted = 0, refused = 0;
  int failed = 0;
  double slowest = 0.0;
  std::string slowest_what;
};

// Failed mutants reported before the run stops.
constexpr int kMaxFailures = 10;

// One mutant through the reader and admission; false when it failed.
bool Try(const std::string& json, const std::string& what, Counts* counts) {
  static const char* const dump = std::getenv("SEGFILL_FUZZ_DUMP");
  if (dump) std::ofstream(dump, std::ios::binary | std::ios::trunc) << json;
  const AdmissionLimits limits;  // the daemon's defaults
  const auto start = std::chrono::steady_clock::now();
  ++counts->mutants;
  v1::Scene scene;
  std::string error;
  bool parsed = false;
  try {
    parsed = ParseSceneJson(json, &scene, &error);
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": ParseSceneJson threw " << e.what() << "\n" << json.substr(0, 4000);
    return false;
  }
  if (!parsed) {
    EXPECT_FALSE(error.empty()) << what;
  } else {
    ++counts->parsed;
    ResourceNeeds needs;
    std::vector<SceneIssue> issues;
    bool admitted = false;
    try {
      admitted =
          AdmitScene(scene, std::string(SEGFILL_SOURCE_DIR) + "/scenes", limits, &needs, &issues);
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": AdmitScene threw " << e.what() << "\n" << json.substr(0, 4000);
      return false;
    }
    if (admitted) {
      ++counts->admitted;
      const RunEstimate& e = needs.estimate;
      const bool ok = issues.empty() && e.steps > 0 && e.time_step > 0.0 &&
                      std::isfinite(e.time_step) && std::isfinite(e.simulated_time) &&
                      e.simulated_time <= limits.max_simulated_time &&
                      e.steps <= limits.max_steps && std::isfinite(e.particle_steps) &&
                      e.particle_steps <= limits.max_particle_steps && e.particles > 0 &&
                      e.particles <= limits.max_particles && needs.memory_bytes > 0 &&
                      needs.memory_bytes <= limits.max_memory_bytes && needs.output_files > 0 &&
                      needs.output_files <= limits.max_output_files;
      EXPECT_TRUE(ok) << what << ": admitted with needs out of bounds: steps " << e.steps << ", dt "
                      << e.time_step << ", simulated " << e.simulated_time << " s, particle-steps "
                      << e.particle_steps << ", particles " << e.particles << ", memory "
                      << needs.memory_bytes << " B, files " << needs.output_files << "\n"
                      << json.substr(0, 4000);
      if (!ok) return false;
    } else {
      ++counts->refused;
      EXPECT_FALSE(issues.empty()) << what << ": refused without an issue\n"
                                   << json.substr(0, 4000);
      for (const auto& issue : issues) {
        EXPECT_FALSE(issue.field.empty() || issue.reason.empty())
            << what << ": issue '" << issue.ToString() << "'\n"
            << json.substr(0, 4000);
        if (issue.field.empty() || issue.reason.empty()) return false;
      }
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (seconds > counts->slowest) {
    counts->slowest = seconds;
    counts->slowest_what = what;
  }
  // a hang in disguise
  EXPECT_LT(seconds, 10.0) << what << "\n" << json.substr(0, 4000);
  return seconds < 10.0;
}

TEST(SceneFuzz, MutantsOfTheShippedScenesAreReadAndAdmittedOrRefused) {
  const std::vector<Seed> scenes = ShippedScenes();
  ASSERT_GE(scenes.size(), 7u);
  const char* env = std::getenv("SEGFILL_FUZZ_SECONDS");
  const double budget = env ? std::atof(env) : 20.0;
  const int64_t max_mutants = env ? INT64_MAX : 3000;
  const std::vector<uint64_t> seeds = {1, 2, 3, 5, 8, 13, 21, 34, 55, 89};
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  Counts counts;
  // each seed runs every scene through 50 mutants; past the list, more seeds
  for (size_t round = 0; elapsed() < budget && counts.mutants < max_mutants; ++round) {
    const uint64_t seed = round < seeds.size() ? seeds[round] : 1000 + round;
    Mutator mutator(seed);
    for (int k = 0; k < 50 && elapsed() < budget && counts.mutants < max_mutants; ++k) {
      for (size_t s = 0; s < scenes.size() && counts.mutants < max_mutants; ++s) {
        const std::string what = "seed " + std::to_string(seed) + " mutant " + std::to_string(k) +
                                 " of " + scenes[s].name;
        Value tree = scenes[s].tree;
        std::string json;
        if (mutator.OneIn(4)) {
          json = scenes[s].text;  // the text as shipped, mutated as text only
        } else {
          for (size_t m = 1 + mutator.Below(3); m > 0; --m) mutator.MutateTree(&tree);
          json = ToJson(tree);
        }
        if (json == scenes[s].text || mutator.OneIn(3)) mutator.MutateText(&json);
        if (!Try(json, what, &counts) && ++counts.failed >= kMaxFailures) {
          std::printf("stopped after %d failures, at %s\n", kMaxFailures, what.c_str());
          return;
        }
      }
    }
  }
  std::printf(
      "scene fuzz: %lld mutants, %lld parsed, %lld admitted, %lld refused, %d failed in %.1f s "
      "(slowest %.3f s: %s)\n",
      static_cast<long long>(counts.mutants), static_cast<long long>(counts.parsed),
      static_cast<long long>(counts.admitted), static_cast<long long>(counts.refused),
      counts.failed, elapsed(), counts.slowest, counts.slowest_what.c_str());
  EXPECT_GT(counts.parsed, 0);
  EXPECT_GT(counts.admitted, 0);
  EXPECT_GT(counts.refused, 0);
}

}  // namespace
}  // namespace segfill
