// Tests of gait/search/config_table: the binary file round-trips byte for byte, and a truncated
// file, another format version, another robot description, another grid, a corrupt byte and a
// partial table are each rejected with an error saying which.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

#include "gait/search/config_table.h"
#include "search_fixtures.h"

#include "tests/support/test_helpers.h"  // last: CMocka's fail() macro clashes with std::ios::fail()

using namespace crawl6::gait::search;
using crawl6::gait::search::testing::synthetic_table;

namespace {

using crawl6::test::slurp;
using crawl6::test::TempDir;

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void expect_load_error(const std::string& path, const LoadOptions& opt, const char* needle) {
  try {
    load_table(path, opt);
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    if (msg.find(needle) == std::string::npos || msg.find(path) == std::string::npos) {
      fail_msg("message '%s' lacks '%s' or the path", e.what(), needle);
    }
    return;
  }
  fail_msg("loaded although it should fail with '%s'", needle);
}

void table_round_trips_and_rewrites_the_same_bytes(void**) {
  const ConfigTable t = synthetic_table(4, 7);
  TempDir dir;
  const std::string a = dir.file("a.bin"), b = dir.file("b.bin");
  save_table(t, a);
  LoadOptions opt;
  opt.expect_robot_hash = t.id.robot_hash;
  opt.expect_grid = &t.id.grid;
  const ConfigTable u = load_table(a, opt);
  assert_true(u.complete());
  assert_string_equal(u.id.robot_hash.c_str(), "0123456789abcdef");
  assert_true(same_grid(u.id.grid, t.id.grid));
  assert_int_equal(u.records.size(), t.records.size());
  assert_memory_equal(u.records.data(), t.records.data(), t.records.size() * sizeof(ConfigRecord));
  save_table(u, b);
  assert_true(slurp(a) == slurp(b));
  // No temporary file is left beside the target.
  assert_int_equal(::access((a + ".tmp." + std::to_string(::getpid())).c_str(), F_OK), -1);
}

void truncated_file_is_rejected(void**) {
  TempDir dir;
  const std::string p = dir.file("trunc.bin");
  save_table(synthetic_table(3, 1), p);
  const std::string bytes = slurp(p);
  write_bytes(p, bytes.substr(0, bytes.size() - 1));
  expect_load_error(p, {}, "truncated");
  write_bytes(p, bytes.substr(0, 100));
  expect_load_error(p, {}, "truncated");
  write_bytes(p, bytes.substr(0, 5));
  expect_load_error(p, {}, "truncated");
  write_bytes(p, bytes + "x");
  expect_load_error(p, {}, "trailing bytes");
  std::remove(p.c_str());
  expect_load_error(p, {}, "cannot open");
}

void other_format_version_is_rejected(void**) {
  TempDir dir;
  const std::string p = dir.file("ver.bin");
  save_table(synthetic_table(3, 2), p);
  std::string bytes = slurp(p);
  const uint32_t v = kConfigFileVersion + 1;
  std::memcpy(&bytes[8], &v, sizeof v);
  write_bytes(p, bytes);
  expect_load_error(p, {}, "format version 2, this program reads version 1");
  bytes[0] = 'X';
  write_bytes(p, bytes);
  expect_load_error(p, {}, "bad magic");
}

void table_for_another_robot_or_grid_is_rejected(void**) {
  TempDir dir;
  const std::string p = dir.file("robot.bin");
  const ConfigTable t = synthetic_table(3, 3);
  save_table(t, p);
  LoadOptions opt;
  opt.expect_robot_hash = "fedcba9876543210";
  expect_load_error(p, opt, "made for robot description 0123456789abcdef");
  GridDefinition other = t.id.grid;
  other.spacing_m *= 1.01;
  LoadOptions g;
  g.expect_grid = &other;
  expect_load_error(p, g, "grid differs");
}

void corrupt_byte_fails_the_checksum(void**) {
  TempDir dir;
  const std::string p = dir.file("corrupt.bin");
  save_table(synthetic_table(3, 4), p);
  std::string bytes = slurp(p);
  bytes[bytes.size() / 2] ^= 0x10;
  write_bytes(p, bytes);
  expect_load_error(p, {}, "checksum mismatch");
}

void partial_table_loads_only_when_allowed(void**) {
  TempDir dir;
  const std::string p = dir.file("partial.bin");
  ConfigTable t = synthetic_table(3, 5);
  t.chunk_done[4] = 0;
  save_table(t, p);
  expect_load_error(p, {}, "partial table (8 of 9 chunks evaluated)");
  LoadOptions opt;
  opt.allow_partial = true;
  const ConfigTable u = load_table(p, opt);
  assert_false(u.complete());
  assert_int_equal(u.chunk_done[4], 0);
}

void save_to_a_missing_directory_names_the_path(void**) {
  try {
    save_table(synthetic_table(2, 6), "/nonexistent-dir/x.bin");
  } catch (const std::runtime_error& e) {
    assert_non_null(std::strstr(e.what(), "/nonexistent-dir/x.bin"));
    return;
  }
  fail_msg("save to a missing directory succeeded");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(table_round_trips_and_rewrites_the_same_bytes),
      cmocka_unit_test(truncated_file_is_rejected),
      cmocka_unit_test(other_format_version_is_rejected),
      cmocka_unit_test(table_for_another_robot_or_grid_is_rejected),
      cmocka_unit_test(corrupt_byte_fails_the_checksum),
      cmocka_unit_test(partial_table_loads_only_when_allowed),
      cmocka_unit_test(save_to_a_missing_directory_names_the_path),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
