#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "io_test_support.hpp"
#include "sphereocc/io/occ3d.hpp"
#include "support/python_oracle.hpp"

namespace io = sphereocc::io;
using sphereocc::test::require_io_error;

TEST_CASE("read_occ3d_labels reads a numpy-written labels.npz and rejects broken ones") {
  const int seed = 13;
  INFO("oracle seed " << seed);
  sphereocc::test::scratch_dir dir;
  const auto oracle = sphereocc::test::run_oracle_into("io_npz_oracle.py", seed, dir);

  const auto labels = io::read_occ3d_labels(dir / "labels.npz");
  CHECK(labels.semantics.size() == 200u * 200u * 16u);
  CHECK(labels.semantics == oracle.at("semantics").as<std::uint8_t>());
  CHECK(labels.mask_lidar == oracle.at("mask_lidar").as<std::uint8_t>());
  CHECK(labels.mask_camera == oracle.at("mask_camera").as<std::uint8_t>());

  const auto bad = [&](const std::string& name, const std::string& fragment) {
    INFO("file " << name);
    const auto path = dir / name;
    require_io_error([&] { (void)io::read_occ3d_labels(path); }, path.string(), fragment);
  };
  bad("labels_missing.npz", "Occ3D labels: missing member 'mask_camera'");
  bad("labels_extra.npz", "Occ3D labels: unexpected member 'flow'");
  bad("labels_dtype.npz", "member 'semantics' is i32 [200, 200, 16], not u8 [200, 200, 16]");
  bad("labels_shape.npz", "member 'mask_lidar' is u8 [200, 200, 15], not u8 [200, 200, 16]");
  bad("stored.npz", "Occ3D labels: missing member 'semantics'");
  // A member cap below the 640000 bytes of one array stops the read before inflating.
  const auto path = dir / "labels.npz";
  require_io_error(
      [&] {
        (void)io::read_occ3d_labels(path, {100000, 1 << 30});
      },
      path.string(), "npz_limits::max_member_bytes");
}
