// The umbrella header: every io header together, and the names the other
// areas code against.
#include <catch2/catch.hpp>

#include "sphereocc/io.hpp"

namespace io = sphereocc::io;

TEST_CASE("the umbrella header offers every reader and writer") {
  CHECK(sphereocc::dtype_size(sphereocc::dtype::f64) == 8);
  CHECK(io::npy_code(sphereocc::dtype::i64) == "i8");
  CHECK(io::safetensors_name(sphereocc::dtype::bf16) == "BF16");
  CHECK(io::safetensors_dtype_from_name("F8_E4M3") == sphereocc::dtype::f8_e4m3);
  CHECK_FALSE(io::safetensors_dtype_from_name("f32").has_value());
  CHECK(io::occ3d_extent_x * io::occ3d_extent_y * io::occ3d_extent_z == 640000);
  const io::io_error e("f.npy", "bad magic");
  CHECK(std::string(e.what()) == "f.npy: bad magic");
  CHECK(e.file() == "f.npy");
  CHECK(e.problem() == "bad magic");
}
