#include "pile.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "chute_packing.h"
#include "size_distribution.h"
#include "test_scenes.h"

namespace segfill::testing {

v1::Scene Pile(int n, double friction, double alpha, v1::RollingModel rolling) {
  v1::Scene scene = TwoMaterialScene(5e6, 0.3, friction, alpha);
  scene.mutable_gravity()->set_z(-9.81);
  scene.mutable_rolling()->set_model(rolling);
  for (auto& m : *scene.mutable_materials())
    m.set_epsd_rolling_friction(rolling == v1::ROLLING_EPSD ? 0.1 : 0.0);
  auto* box = scene.add_walls();
  box->set_material("wall");
  box->mutable_box()->mutable_max()->set_x(0.05);
  box->mutable_box()->mutable_max()->set_y(0.05);
  box->mutable_box()->mutable_max()->set_z(0.5);
  box->mutable_box()->set_open_top(true);
  std::mt19937_64 rng(17);
  std::vector<double> d(static_cast<size_t>(n));
  for (double& di : d) di = 0.003 + 0.006 * Uniform01(rng);
  const auto packing = PackSpheres(Vec3(0, 0, 0), Vec3(0.05, 0.05, 0.2), d, rng);
  EXPECT_TRUE(packing.error.empty());
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Vec3& c = packing.centres[i];
    auto* p = AddParticle(&scene, c.x(), c.y(), c.z(), packing.diameters[i]);
    p->mutable_angular_velocity()->set_x(20.0 * (Uniform01(rng) - 0.5));
    p->mutable_velocity()->set_x(0.3 * (Uniform01(rng) - 0.5));
    p->mutable_velocity()->set_y(0.3 * (Uniform01(rng) - 0.5));
    p->mutable_velocity()->set_z(0.3 * (Uniform01(rng) - 0.5));
  }
  return scene;
}

void ExpectSameState(const State& a, const State& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]) << "particle " << i;
    ASSERT_EQ(a.v[i], b.v[i]) << "particle " << i;
    ASSERT_EQ(a.w[i], b.w[i]) << "particle " << i;
  }
}

int TouchingPairs(const State& s) {
  int touching = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    for (int32_t k = s.contacts.row[i]; k < s.contacts.row[i + 1]; ++k) {
      const auto j = static_cast<size_t>(s.contacts.partner[static_cast<size_t>(k)]);
      touching += (s.x[j] - s.x[i]).norm() < s.radius[i] + s.radius[j];
    }
  }
  return touching;
}

void ExpectSameEnd(const State& one, const State& two) {
  EXPECT_GT(TouchingPairs(one), 0);
  ExpectSameState(one, two);
  EXPECT_EQ(one.energy.dissipated_damping, two.energy.dissipated_damping);
  EXPECT_EQ(one.energy.dissipated_friction, two.energy.dissipated_friction);
  EXPECT_EQ(one.energy.dissipated_rolling, two.energy.dissipated_rolling);
}

}  // namespace segfill::testing
