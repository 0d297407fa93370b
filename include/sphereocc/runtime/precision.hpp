// The precision of the runtime's products (rt::executor,
// model::options::precision): the operands of convolutions and linear
// layers in float or in bf16; accumulation is float in both
// (runtime/kernels/conv.hpp).
#pragma once

namespace sphereocc::rt::kernels {

enum class precision { f32, bf16 };

}  // namespace sphereocc::rt::kernels
