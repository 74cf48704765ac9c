// Truncated log-normal number distribution of diameters.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

namespace segfill {

struct LogNormalSizes {
  double geometric_mean;  // m
  double geometric_std;   // -, >= 1
  double d_min;           // m
  double d_max;           // m
};

// Fraction of the truncated number distribution with diameter < d.
double SizeCdf(const LogNormalSizes& sizes, double d);

// Diameter at number fraction u in [0, 1] of the truncated law, m.
double SizeQuantile(const LogNormalSizes& sizes, double u);

// Mean sphere volume of the truncated law, m^3 (numerical quadrature).
double MeanSphereVolume(const LogNormalSizes& sizes);

// Draws diameters from rng until their total sphere volume reaches
// solid_volume (m^3), or exactly count diameters when count > 0.
std::vector<double> SampleDiameters(const LogNormalSizes& sizes, double solid_volume, int64_t count,
                                    std::mt19937_64& rng);

// Standard normal CDF and its inverse (Acklam's rational fit plus one Newton
// step, |error| < 1e-12).
double NormalCdf(double x);
double NormalQuantile(double p);

// A uniform double in [0, 1) from 53 random bits: reproducible across
// standard libraries, unlike std::uniform_real_distribution.
inline double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace segfill
