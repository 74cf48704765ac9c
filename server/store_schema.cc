// The schema of the result database, one migration per user_version.
// Never edit a released migration: append a new one.
#include "server/store_schema.h"

namespace segfill::server {

const std::vector<std::string>& Migrations() {
  static const std::vector<std::string> kMigrations = {
      // 1: jobs, scenes, results and the per-class tables
      R"sql(
CREATE TABLE scenes (
  sha256               TEXT PRIMARY KEY,  -- of scene_json
  name                 TEXT NOT NULL,
  description          TEXT NOT NULL,
  chute_material       TEXT,              -- NULL without a chute
  feed_velocity        REAL,              -- m/s
  chute_particle_count INTEGER,           -- 0 = fill the chute
  explicit_particles   INTEGER NOT NULL,
  container_width      REAL,              -- m
  container_depth      REAL,              -- m
  container_height     REAL,              -- m
  max_time             REAL,              -- s of simulated time
  seed                 INTEGER NOT NULL,
  scene_json           TEXT NOT NULL,     -- canonical JSON (engine's form)
  scene                BLOB NOT NULL,     -- serialized segfill.v1.Scene
  created_at           TEXT NOT NULL      -- UTC, ISO 8601
);
CREATE INDEX scenes_by_material ON scenes(chute_material, feed_velocity);

CREATE TABLE jobs (
  id                INTEGER PRIMARY KEY,
  name              TEXT NOT NULL,
  owner             TEXT NOT NULL,
  priority          INTEGER NOT NULL DEFAULT 0,
  state             TEXT NOT NULL
                    CHECK (state IN ('queued', 'running', 'completed', 'failed', 'cancelled')),
  scene_sha256      TEXT NOT NULL REFERENCES scenes(sha256),
  cache_key         TEXT NOT NULL,        -- sha256 of scene_json + engine version
  engine_version    TEXT NOT NULL,
  client_request_id TEXT,                 -- NULL when the client gave none
  forced            INTEGER NOT NULL DEFAULT 0,
  submitted_at      TEXT NOT NULL,
  started_at        TEXT,
  finished_at       TEXT,
  attempts          INTEGER NOT NULL DEFAULT 0,
  fraction          REAL NOT NULL DEFAULT 0,
  simulated_time    REAL,                 -- s, at the end of the run
  error_code        TEXT,                 -- when failed: the engine's RunError
  error_message     TEXT,
  error_step        INTEGER,
  error_particle    INTEGER,
  error_quantity    TEXT,
  UNIQUE (owner, client_request_id)
);
CREATE INDEX jobs_queue ON jobs(state, priority DESC, id);
CREATE INDEX jobs_by_cache_key ON jobs(cache_key, state);
CREATE INDEX jobs_by_scene ON jobs(scene_sha256);
CREATE INDEX jobs_by_owner ON jobs(owner, id);
CREATE INDEX jobs_by_name ON jobs(name, id);

CREATE TABLE labels (
  job_id INTEGER NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  key    TEXT NOT NULL,
  value  TEXT NOT NULL,
  PRIMARY KEY (job_id, key)
);
CREATE INDEX labels_by_key_value ON labels(key, value);

CREATE TABLE results (
  job_id                    INTEGER PRIMARY KEY REFERENCES jobs(id) ON DELETE CASCADE,
  engine_version            TEXT NOT NULL,
  particles                 INTEGER NOT NULL,
  steps                     INTEGER NOT NULL,
  time_step                 REAL NOT NULL,   -- s
  simulated_time            REAL NOT NULL,   -- s
  wall_time                 REAL NOT NULL,   -- s
  particle_steps_per_second REAL NOT NULL,
  threads                   INTEGER NOT NULL,
  end_reason                TEXT NOT NULL,   -- 'at_rest' or 'max_time'
  max_overlap_ratio         REAL NOT NULL,
  energy_relative_error     REAL,
  x_sections                INTEGER NOT NULL,
  z_sections                INTEGER NOT NULL,
  x_min                     REAL NOT NULL,   -- m
  x_max                     REAL NOT NULL,   -- m
  z_bottom                  REAL NOT NULL,   -- m
  z_top                     REAL NOT NULL,   -- m
  normalization             TEXT NOT NULL,
  bed_sha256                TEXT NOT NULL,   -- the final bed, a file in the data dir
  bed_file                  TEXT NOT NULL,   -- relative to the data dir
  bed_particles             INTEGER NOT NULL,
  summary                   BLOB NOT NULL,   -- serialized segfill.v1.RunSummary
  segregation               BLOB NOT NULL    -- serialized segfill.v1.Segregation
);

CREATE TABLE class_indices (
  job_id            INTEGER NOT NULL REFERENCES results(job_id) ON DELETE CASCADE,
  class_index       INTEGER NOT NULL,  -- 1-based: 1 = finest (Dp1)
  d_low             REAL NOT NULL,     -- m
  d_high            REAL NOT NULL,     -- m
  count             INTEGER NOT NULL,
  segregation_index REAL,              -- I_seg (Eq. 3), %; NULL if the class is empty
  rows_used         INTEGER NOT NULL,
  PRIMARY KEY (job_id, class_index)
);

CREATE TABLE percolation_indices (
  job_id         INTEGER NOT NULL REFERENCES results(job_id) ON DELETE CASCADE,
  i              INTEGER NOT NULL,  -- finer class, 1-based
  j              INTEGER NOT NULL,  -- coarser class, 1-based
  first_position INTEGER NOT NULL,
  last_position  INTEGER NOT NULL,
  a              REAL,              -- a_ij (Eq. 4); NULL with a reason
  points         INTEGER NOT NULL,
  reason         TEXT NOT NULL,
  PRIMARY KEY (job_id, i, j, first_position, last_position)
);

CREATE TABLE maps (
  job_id        INTEGER NOT NULL REFERENCES results(job_id) ON DELETE CASCADE,
  class_index   INTEGER NOT NULL,  -- 1-based
  x_section     INTEGER NOT NULL,  -- 1-based position number along x
  z_section     INTEGER NOT NULL,  -- 1-based row from the floor
  count         INTEGER NOT NULL,  -- n_i(x, z)
  concentration REAL,              -- C_i(x, z), %, in the run's normalization
  PRIMARY KEY (job_id, class_index, x_section, z_section)
);

CREATE TABLE mean_concentrations (
  job_id             INTEGER NOT NULL REFERENCES results(job_id) ON DELETE CASCADE,
  class_index        INTEGER NOT NULL,
  x_section          INTEGER NOT NULL,
  mean_concentration REAL NOT NULL,  -- Cbar_i(x), %
  PRIMARY KEY (job_id, class_index, x_section)
);
)sql",
      // 2: what each job was expected to cost and what it took; throughput calibrations
      R"sql(
CREATE TABLE estimates (
  job_id                    INTEGER PRIMARY KEY REFERENCES jobs(id) ON DELETE CASCADE,
  accuracy                  TEXT NOT NULL,  -- 'draft', 'standard', 'fine', 'unspecified'
  rayleigh_fraction         REAL NOT NULL,
  stiffness_scale           REAL NOT NULL,
  time_step                 REAL NOT NULL,  -- s
  particles                 INTEGER NOT NULL,
  steps                     INTEGER NOT NULL,
  particle_steps            REAL NOT NULL,
  simulated_time            REAL NOT NULL,  -- s, expected
  threads                   INTEGER NOT NULL,
  particle_steps_per_second REAL,           -- assumed throughput; NULL = unknown
  throughput_source         TEXT NOT NULL,  -- 'past_jobs', 'calibration' or ''
  wall_time                 REAL,           -- s, expected; NULL = unknown
  estimate                  BLOB NOT NULL,  -- serialized segfill.v1.JobEstimate
  created_at                TEXT NOT NULL,
  actual_steps              INTEGER,        -- filled when the job completes
  actual_particle_steps     REAL,
  actual_simulated_time     REAL,           -- s
  actual_wall_time          REAL,           -- s
  wall_time_ratio           REAL            -- actual / expected wall time
);

CREATE TABLE calibrations (
  id                        INTEGER PRIMARY KEY,
  measured_at               TEXT NOT NULL,
  threads                   INTEGER NOT NULL,
  particles                 INTEGER NOT NULL,
  particle_steps_per_second REAL NOT NULL,
  wall_time                 REAL NOT NULL   -- s the calibration run took
);
)sql",
      // 3: the Slurm jobs that ran each job (segfilld serve --executor slurm)
      R"sql(
CREATE TABLE slurm_jobs (
  id            INTEGER PRIMARY KEY,
  job_id        INTEGER NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  slurm_job_id  INTEGER NOT NULL,  -- sbatch's job id
  state         TEXT NOT NULL,     -- Slurm's state as last seen: PENDING, RUNNING, TIMEOUT, ...; VANISHED
  node          TEXT,              -- the node it ran on (NodeList)
  partition     TEXT,              -- as submitted; NULL = the cluster's default
  account       TEXT,
  time_limit    TEXT,
  cpus_per_task INTEGER NOT NULL,
  mem           TEXT,
  active        INTEGER NOT NULL DEFAULT 1,  -- 1 while the daemon follows it
  outcome       TEXT,              -- once inactive: completed, failed, cancelled, resubmitted
  reason        TEXT,              -- why it ended so (what the job wrote, Slurm's state)
  submitted_at  TEXT NOT NULL,
  started_at    TEXT,
  ended_at      TEXT
);
CREATE INDEX slurm_jobs_by_job ON slurm_jobs(job_id, id);
CREATE INDEX slurm_jobs_active ON slurm_jobs(active, job_id);
)sql",
      // 4: submissions as records (a cache hit is a row of its own pointing at
      // the job that ran), who submitted from where, provenance, the files a
      // run kept, low-count classes
      R"sql(
ALTER TABLE jobs ADD COLUMN note TEXT NOT NULL DEFAULT '';
ALTER TABLE jobs ADD COLUMN result_job_id INTEGER REFERENCES jobs(id);  -- the job whose run answers this one
ALTER TABLE jobs ADD COLUMN client_version TEXT;   -- the submitting client, as it described itself
ALTER TABLE jobs ADD COLUMN client_command TEXT;
ALTER TABLE jobs ADD COLUMN client_host TEXT;
ALTER TABLE jobs ADD COLUMN client_os_user TEXT;
ALTER TABLE jobs ADD COLUMN run_host TEXT;         -- the host whose process ran the job
ALTER TABLE jobs ADD COLUMN parent_job_id INTEGER REFERENCES jobs(id);  -- whose bed its particles are
CREATE INDEX jobs_by_result_job ON jobs(result_job_id);

-- a submission the cache answered follows its job's state, unless cancelled by its owner
CREATE TRIGGER jobs_shared_state AFTER UPDATE OF state, fraction ON jobs
WHEN NEW.result_job_id IS NULL
BEGIN
  UPDATE jobs SET state = NEW.state, started_at = NEW.started_at,
    finished_at = NEW.finished_at, fraction = NEW.fraction, simulated_time = NEW.simulated_time,
    attempts = NEW.attempts, error_code = NEW.error_code, error_message = NEW.error_message,
    error_step = NEW.error_step, error_particle = NEW.error_particle,
    error_quantity = NEW.error_quantity, run_host = NEW.run_host
  WHERE result_job_id = NEW.id AND state <> 'cancelled';
END;

ALTER TABLE class_indices ADD COLUMN low_count INTEGER NOT NULL DEFAULT 0;  -- count below the minimum

CREATE TABLE artifacts (
  job_id       INTEGER NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  path         TEXT NOT NULL,     -- relative to DATA_DIR/results/job-<job_id>/
  kind         TEXT NOT NULL,     -- bed, summary, scene, vtk, snapshot, collection, geometry, figure, log
  size_bytes   INTEGER NOT NULL,
  sha256       TEXT NOT NULL,
  content_type TEXT NOT NULL,
  PRIMARY KEY (job_id, path)
);
)sql",
      // 5: what the web page's jobs table filters and sorts on (store_web.cc)
      R"sql(
ALTER TABLE scenes ADD COLUMN material TEXT;  -- the chute's, else the first explicit particle's
UPDATE scenes SET material = COALESCE(chute_material, CASE WHEN json_valid(scene_json)
  THEN json_extract(scene_json, '$.particles[0].material') END);
CREATE TRIGGER scenes_material AFTER INSERT ON scenes
WHEN NEW.material IS NULL
BEGIN
  UPDATE scenes SET material = COALESCE(NEW.chute_material, CASE WHEN json_valid(NEW.scene_json)
    THEN json_extract(NEW.scene_json, '$.particles[0].material') END) WHERE sha256 = NEW.sha256;
END;
CREATE INDEX scenes_by_web_material ON scenes(material);
CREATE INDEX jobs_by_state_id ON jobs(state, id);
)sql",
  };
  return kMigrations;
}

}  // namespace segfill::server
