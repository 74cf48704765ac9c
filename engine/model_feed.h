// The feed chute's part of CompileModel (model.cc), internal to the engine.
#pragma once

#include <cstdint>
#include <vector>

#include "model.h"
#include "validate.h"

namespace segfill {

// The chute's column at t = 0, sorted by release time (lowest centre first):
// the diameters are drawn, then packed (or, !pack, spaced as an even column:
// CompileOptions::pack_chute), from one generator seeded with seed, in that
// order. false with an issue when the packing fails.
bool CompileFeeder(const v1::Chute& chute, int material, uint64_t seed, bool pack, Feeder* feeder,
                   std::vector<SceneIssue>* issues);

}  // namespace segfill
