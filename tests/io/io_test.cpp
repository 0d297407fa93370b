// The umbrella header: every io header together, and the names the other
// areas code against.
#include <catch2/catch.hpp>

#include "sphereocc/io.hpp"

namespace io = sphereocc::io;

TEST_CASE("the umbrella header offers every reader and writer") {
  CHECK(io::dtype_size(io::dtype::f8) == 8);
  CHECK(io::dtype_bits(io::safetensors_dtype::bf16) == 16);
  CHECK(io::safetensors_dtype_from_name("F8_E4M3") == io::safetensors_dtype::f8_e4m3);
  CHECK_FALSE(io::safetensors_dtype_from_name("f32").has_value());
  CHECK(io::occ3d_extent_x * io::occ3d_extent_y * io::occ3d_extent_z == 640000);
  const io::io_error e("f.npy", "bad magic");
  CHECK(std::string(e.what()) == "f.npy: bad magic");
  CHECK(e.file() == "f.npy");
  CHECK(e.problem() == "bad magic");
}
