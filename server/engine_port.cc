#include "server/engine_port.h"

#include "engine/scene_io.h"
#include "engine/validate.h"

namespace segfill::server {
namespace {

class RealEngine : public EnginePort {
 public:
  std::vector<FieldError> Validate(const v1::Scene& scene) override {
    std::vector<FieldError> out;
    for (const SceneIssue& issue : ValidateScene(scene)) out.push_back({issue.field, issue.reason});
    return out;
  }
  std::vector<FieldError> Admit(const v1::Scene& scene, const AdmissionLimits& limits,
                                ResourceNeeds* needs) override {
    std::vector<SceneIssue> issues;
    std::vector<FieldError> out;
    if (!AdmitScene(scene, ".", limits, needs, &issues)) {
      for (const SceneIssue& issue : issues) out.push_back({issue.field, issue.reason});
    }
    return out;
  }
  std::string CanonicalJson(const v1::Scene& scene) override { return CanonicalSceneJson(scene); }
  std::string Version() override { return EngineVersion(); }
  RunOutcome Run(const v1::Scene& scene, const RunControl& control) override {
    return RunScene(scene, control);
  }
  void WriteOutputs(const std::filesystem::path& dir, const RunOutcome& outcome) override {
    WriteRunOutputs(dir, outcome);
  }
  bool Estimate(const v1::Scene& scene, RunEstimate* estimate, std::string* error) override {
    std::vector<SceneIssue> issues;
    if (EstimateRun(scene, ".", estimate, &issues)) return true;
    *error = FormatIssues(issues);
    return false;
  }
  v1::Scene CalibrationScene() override { return segfill::CalibrationScene(); }
};

}  // namespace

std::unique_ptr<EnginePort> MakeEngine() { return std::make_unique<RealEngine>(); }

}  // namespace segfill::server
