// Result of the configuration evaluation (thesis 3.3.1, Fig. 3.6): one compact record per grid
// configuration, and the binary file that stores them (header, chunk map, records, checksum).
//
// File layout (all little-endian, packed; see docs in gait/search/README.md):
//   FileHeader (kHeaderBytes) | chunk_done[chunk_count] (uint8) | records[config_count] |
//   trailer: uint64 FNV-1a 64 of every byte before it.
// A file is written to "<path>.tmp.<pid>", fsync'd and renamed over <path>, so a reader sees the
// old file, the new file, or none -- never a half-written one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gait/search/grid.h"

namespace crawl6::gait::search {

inline constexpr char kConfigFileMagic[8] = {'C', 'R', 'W', '6', 'C', 'F', 'G', '1'};
inline constexpr uint32_t kConfigFileVersion = 1;

// Bits of ConfigRecord::flags.
enum ConfigFlag : uint8_t {
  kEvaluated = 1u << 0,   // the record holds a result (cleared in unfinished chunks of a partial file)
  kIkOk = 1u << 1,        // whole-robot IK converged with all four feet on their targets
  kWithinLimits = 1u << 2,
  kClearanceOk = 1u << 3, // self-collision clearance >= the description's minimum (checked within the limits only)
  kFeasible = 1u << 4,    // kIkOk && kWithinLimits && kClearanceOk ("reachable" in Fig. 3.16)
  // Rejected by the prefilter before the IK (EvalOptions::prefilter): not feasible, and nothing
  // else is known -- kIkOk, kWithinLimits, kClearanceOk are clear and every other field is zero.
  kRejected = 1u << 5,
};

// One configuration. 60 bytes; floats because single precision is far below the grid spacing.
#pragma pack(push, 1)
struct ConfigRecord {
  uint8_t flags = 0;
  uint8_t in_sp = 0;        // bit f-1: CoM projection inside SP_f (support triangle without foot f)
  uint8_t limit_mask = 0;   // bit j: servo j+1 outside its limits
  uint8_t branch = 0;       // assembly branch id from the IK (0 = the design branch)
  float com_xy_m[2] = {0, 0};       // CoM projected on the floor, frame F
  float margin_m[kFeet] = {0, 0, 0, 0};  // signed distance CoM -> nearest edge of SP_f, > 0 inside
  float motor_rad[6] = {0, 0, 0, 0, 0, 0};
  float ik_residual_m = 0;  // largest foot position error of the solve
  float clearance_m = 0;    // smallest self-collision clearance (0 unless kWithinLimits)

  bool has(ConfigFlag f) const { return (flags & f) != 0; }
  bool in_support(int foot) const { return (in_sp >> (foot - 1)) & 1u; }
};
#pragma pack(pop)
static_assert(sizeof(ConfigRecord) == 60, "ConfigRecord layout is part of the file format");

// What a table was computed from: written into the header, checked on load.
struct TableIdentity {
  std::string robot_hash;      // RobotDescription::content_hash, 16 hex chars
  GridDefinition grid;
};

struct ConfigTable {
  TableIdentity id;
  std::vector<Chunk> chunks;          // snake_chunks(grid.n)
  std::vector<uint8_t> chunk_done;    // 1 = every record of that chunk is evaluated
  std::vector<ConfigRecord> records;  // indexed by eq. 3.2

  bool complete() const;
  uint64_t evaluated_count() const;
  uint64_t pending_count() const;  // configurations in chunks not yet done
};

// An empty table (nothing evaluated) for `id`.
ConfigTable make_table(const TableIdentity& id);

// Write atomically (temp file, fsync, rename, fsync of the directory). Throws std::runtime_error
// naming the path and the failing call.
void save_table(const ConfigTable& t, const std::string& path);

struct LoadOptions {
  bool allow_partial = false;         // accept a table with unfinished chunks (for --resume)
  std::string expect_robot_hash;      // non-empty: reject a table made for another description
  const GridDefinition* expect_grid = nullptr;  // non-null: reject another grid
};
// Throws std::runtime_error naming the file and what is wrong (truncated, bad magic, other format
// version, other record size, other robot description, other grid, checksum mismatch, partial).
ConfigTable load_table(const std::string& path, const LoadOptions& opt = {});

// Grids equal to the last bit of every stored double.
bool same_grid(const GridDefinition& a, const GridDefinition& b);

// FNV-1a 64 over bytes (incremental: pass the previous value as `h`).
uint64_t fnv1a64(const void* data, size_t len, uint64_t h = 0xcbf29ce484222325ull);

}  // namespace crawl6::gait::search
