// Contact traces (traces.csv, written by the engine's engine/trace.cc) read
// back and summarised per contact: peak overlap and force, time in contact
// and the rebound's restitution, as `segfill trace summarize` prints them.
// SI units throughout.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace segfill::analysis {

// The columns of traces.csv, in order (docs/outputs.md): one row per traced
// contact and step, from particle i's side.
inline constexpr std::string_view kTraceCsvHeader =
    "time,step,i,j,wall,overlap,normal_force,damping_force,sliding,tangential_force,ft_x,ft_y,"
    "ft_z,normal_velocity,tangential_velocity,vt_x,vt_y,vt_z,rolling_torque,m_x,m_y,m_z,"
    "rolling_spin,wr_x,wr_y,wr_z,n_x,n_y,n_z";

// What a summary reads of one row.
struct TraceRow {
  double time = 0.0;  // s
  int64_t step = 0;
  int64_t i = 0;              // particle id
  int64_t j = -1;             // the other particle's id; -1 for a wall
  std::string wall;           // the wall's label ("walls[0]", "container.floor"); empty for a pair
  double overlap = 0.0;       // m
  double normal_force = 0.0;  // N
  double tangential_force = 0.0;                    // N, |F_t|
  double normal_velocity = 0.0;                     // m/s, > 0 approaching
  double tangential_velocity[3] = {0.0, 0.0, 0.0};  // m/s, of the contact point
};

// Reads the rows of a traces.csv text; the columns are found by name, so
// extra or reordered ones are fine. False with *error "line N: reason".
bool ParseTraceCsv(std::string_view text, std::vector<TraceRow>* rows, std::string* error);

// "3-7" for a pair, "3-walls[0]" for a wall: how tables name a contact.
std::string ContactLabel(int64_t i, int64_t j, const std::string& wall);

// One contact, from the first row it touched to the last: rows of the same
// i, j and wall a trace interval apart (the interval is the smallest step
// gap between two rows of one contact in the file).
struct ContactSummary {
  int64_t i = 0, j = -1;
  std::string wall;
  int64_t first_step = 0, last_step = 0, rows = 0;
  double start_time = 0.0;  // s, of the first row
  // s: (last_step - first_step + interval) steps, the steps it touched
  double duration = 0.0;
  double peak_overlap = 0.0;        // m
  double peak_normal_force = 0.0;   // N
  double max_friction_ratio = 0.0;  // the largest |F_t| / F_n over its rows with F_n > 0
  // the normal velocity of its first and last row (m/s, > 0 approaching) and
  // -out/in (NaN without approach); the tangential velocity's length in its
  // first row and the last row's along it, and out/in (NaN where the first
  // has no tangential velocity). Of a contact still touching when the run
  // ended they are its last row's, not a rebound's.
  double normal_velocity_in = 0.0, normal_velocity_out = 0.0;
  double tangential_velocity_in = 0.0, tangential_velocity_out = 0.0;
  double restitution_normal = 0.0, restitution_tangential = 0.0;
};

// The contacts of the rows, ordered by i, j, wall and first step.
std::vector<ContactSummary> SummarizeContacts(const std::vector<TraceRow>& rows);

// {"contacts": [{"contact", "i", "j", "wall", "first_step", "last_step",
//  "rows", "start_time", "duration", "peak_overlap", "peak_normal_force",
//  "max_friction_ratio", "normal_velocity_in", "normal_velocity_out",
//  "tangential_velocity_in", "tangential_velocity_out", "restitution_normal",
//  "restitution_tangential"}]}: SI units, j and wall null
// where they do not apply, NaN as null.
std::string ContactSummariesJson(const std::vector<ContactSummary>& contacts);

}  // namespace segfill::analysis
