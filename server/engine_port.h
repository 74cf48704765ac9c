// What the core needs from the engine, behind an interface so that the queue
// can be tested with a scripted runner. MakeEngine() is the real one.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "engine/admission.h"
#include "engine/estimate.h"
#include "engine/runner.h"
#include "segfill/v1/scene.pb.h"
#include "server/status.h"

namespace segfill::server {

class EnginePort {
 public:
  virtual ~EnginePort() = default;
  virtual std::vector<FieldError> Validate(const v1::Scene& scene) = 0;
  // Admission (engine/admission.h): every problem with its field path, and
  // what the run needs within limits. By default Validate alone, needs unknown
  // (zero), which is all a scripted engine gives.
  virtual std::vector<FieldError> Admit(const v1::Scene& scene, const AdmissionLimits& limits,
                                        ResourceNeeds* needs) {
    (void)limits;
    *needs = ResourceNeeds();
    return Validate(scene);
  }
  virtual std::string CanonicalJson(const v1::Scene& scene) = 0;
  virtual std::string Version() = 0;
  virtual RunOutcome Run(const v1::Scene& scene, const RunControl& control) = 0;
  // bed.csv (and the rest of the runner's files) into dir.
  virtual void WriteOutputs(const std::filesystem::path& dir, const RunOutcome& outcome) = 0;
  // The cost of a run before it runs (engine/estimate.h); false (with the
  // reason) when there is none, which is all a scripted engine gives.
  virtual bool Estimate(const v1::Scene& scene, RunEstimate* estimate, std::string* error) {
    (void)scene;
    (void)estimate;
    *error = "this engine gives no estimates";
    return false;
  }
  // The scene of the throughput calibration; empty (none) by default.
  virtual v1::Scene CalibrationScene() { return v1::Scene(); }
};

// The engine of segfilld run (engine/runner.h).
std::unique_ptr<EnginePort> MakeEngine();

}  // namespace segfill::server
