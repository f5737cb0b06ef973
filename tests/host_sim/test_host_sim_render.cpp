// Offscreen frames of the host simulation: headless EGL rendering writes non-blank top/side PNGs;
// the PNG writer's output has a valid signature, header and CRCs.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <zlib.h>

#include "host_sim/output.h"
#include "host_sim/render.h"
#include "tests/host_sim/host_sim_test_support.h"
#include "tests/support/test_helpers.h"

namespace {

using namespace crawl6;

using test::slurp;
using test::TempDir;

std::uint32_t be32(const std::string& s, std::size_t at) {
  return (std::uint32_t(std::uint8_t(s[at])) << 24) | (std::uint32_t(std::uint8_t(s[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(s[at + 2])) << 8) | std::uint32_t(std::uint8_t(s[at + 3]));
}

// Walks the chunks, checks every CRC, returns the inflated image bytes (filter byte + RGB rows).
std::string decode_png(const std::string& png, int* w, int* h) {
  assert_true(png.size() > 8 && png.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
  std::string idat;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::uint32_t len = be32(png, at);
    const std::string type = png.substr(at + 4, 4);
    const std::uint32_t crc = static_cast<std::uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(png.data() + at + 4), static_cast<uInt>(len + 4)));
    assert_true(crc == be32(png, at + 8 + len));
    if (type == "IHDR") {
      *w = static_cast<int>(be32(png, at + 8));
      *h = static_cast<int>(be32(png, at + 12));
    }
    if (type == "IDAT") idat += png.substr(at + 8, len);
    at += 12 + len;
  }
  std::vector<unsigned char> raw(static_cast<std::size_t>(*h) * (3 * *w + 1));
  uLongf raw_len = raw.size();
  assert_int_equal(uncompress(raw.data(), &raw_len, reinterpret_cast<const Bytef*>(idat.data()), idat.size()), Z_OK);
  assert_int_equal(raw_len, raw.size());
  return std::string(raw.begin(), raw.end());
}

void png_writer_round_trips_through_zlib_with_valid_crcs(void**) {
  const int w = 5, h = 3;
  std::vector<unsigned char> rgb(3 * w * h);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<unsigned char>(i * 7);
  TempDir dir;
  const std::string path = dir.file("rgb.png");
  host_sim::write_png_rgb(path, rgb.data(), w, h);
  int rw = 0, rh = 0;
  const std::string raw = decode_png(slurp(path), &rw, &rh);
  assert_int_equal(rw, w);
  assert_int_equal(rh, h);
  for (int y = 0; y < h; ++y) {
    assert_int_equal(raw[y * (3 * w + 1)], 0);
    assert_memory_equal(raw.data() + y * (3 * w + 1) + 1, rgb.data() + y * 3 * w, 3 * w);
  }
}

void renders_non_blank_top_and_side_views_headless(void**) {
  const gait::RobotDescription& robot = test::reference_robot();
  host_sim::MujocoErrorScope errors;
  host_sim::RobotModel model(robot, gait::mjcf::MjcfOptions{});
  const TempDir tmp;
  const std::string dir = tmp.file("frames");
  host_sim::make_directories(dir);
  {
    host_sim::FrameRenderer renderer(model, 160, 120);
    renderer.render(model, dir, 7);
  }
  for (const char* view : {"top", "side"}) {
    int w = 0, h = 0;
    const std::string raw = decode_png(slurp(dir + "/" + view + "_00007.png"), &w, &h);
    assert_int_equal(w, 160);
    assert_int_equal(h, 120);
    // The robot is in the picture: many distinct colours, not a uniform background.
    std::vector<bool> seen(1 << 12);
    int distinct = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const unsigned char* p = reinterpret_cast<const unsigned char*>(raw.data()) + y * (3 * w + 1) + 1 + 3 * x;
        const int key = (p[0] >> 4) << 8 | (p[1] >> 4) << 4 | (p[2] >> 4);
        if (!seen[key]) ++distinct;
        seen[key] = true;
      }
    }
    std::printf("%s view: %d distinct colours\n", view, distinct);
    assert_true(distinct > 5);
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(png_writer_round_trips_through_zlib_with_valid_crcs),
      cmocka_unit_test(renders_non_blank_top_and_side_views_headless),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
