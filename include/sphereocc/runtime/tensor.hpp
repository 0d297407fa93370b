// Tensors of the runtime: a dtype, a shape, row-major strides, data, a name.
//
// Layout (the runtime's choice, documented in docs/runtime.md): every
// feature tensor is channels-last and contiguous — images [N][H][W][C],
// volumes [N][D0][D1][D2][C], token sets [N][C] — so that convolutions and
// linears are matrix products over the channel axis without transposes.
// PyTorch's layouts are converted once, at weight load (runtime/weights.hpp).
//
// Storage is either owned (64-byte aligned, counted by allocation_counter so
// tests can check the planner's memory figures) or a view of memory someone
// else owns (a memory-mapped weights file, a planner arena).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <initializer_list>
#include <memory>
#include <new>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/core/dtype.hpp"
#include "sphereocc/core/shape.hpp"

namespace sphereocc::rt {

// The library's element types and shapes (core/dtype.hpp, core/shape.hpp).
// The runtime's kernels take f32, i32, i64 and u8 tensors of rank ≤
// max_rank; every tensor is checked when it is made (tensor::empty, view,
// reshaped), so no kernel sees a larger rank.
using sphereocc::dtype;
using sphereocc::dtype_of;
using sphereocc::dtype_size;
using sphereocc::shape;
inline constexpr std::size_t max_rank = 6;

// Throws std::invalid_argument naming `name` when `s` has a rank over max_rank.
inline void check_rank(const shape& s, const std::string& name) {
  if (s.rank() > max_rank)
    throw std::invalid_argument("tensor " + name + ": rank " + std::to_string(s.rank()) + " of " + s.str() +
                                " exceeds the runtime's " + std::to_string(max_rank));
}

// Bytes currently and at most allocated by the runtime's owned storage.
struct allocation_counter {
  static inline std::atomic<std::int64_t> current{0};
  static inline std::atomic<std::int64_t> peak{0};
  static void add(std::int64_t bytes) {
    const auto now = current += bytes;
    for (auto p = peak.load(); now > p && !peak.compare_exchange_weak(p, now);) {}
  }
  static void reset_peak() { peak = current.load(); }
};

inline constexpr std::size_t storage_alignment = 64;

// Returns: owned, 64-byte aligned, uninitialised storage of `bytes` bytes.
// Throws std::bad_alloc.
inline std::shared_ptr<std::byte> allocate_storage(std::size_t bytes) {
  const std::size_t rounded = (bytes + storage_alignment - 1) / storage_alignment * storage_alignment;
  auto* p = static_cast<std::byte*>(
      ::operator new(rounded == 0 ? storage_alignment : rounded, std::align_val_t{storage_alignment}));
  allocation_counter::add(static_cast<std::int64_t>(rounded));
  return {p, [rounded](std::byte* q) {
            allocation_counter::add(-static_cast<std::int64_t>(rounded));
            ::operator delete(q, std::align_val_t{storage_alignment});
          }};
}

// A contiguous row-major tensor (strides are implied by the shape).
class tensor {
 public:
  tensor() = default;

  // Returns: an owned tensor of uninitialised elements.
  static tensor empty(dtype type, const rt::shape& s, std::string name = {}) {
    check_rank(s, name);
    tensor t;
    t.type_ = type;
    t.shape_ = s;
    t.owner_ = allocate_storage(static_cast<std::size_t>(s.numel()) * dtype_size(type));
    t.data_ = t.owner_.get();
    t.name_ = std::move(name);
    return t;
  }
  static tensor zeros(dtype type, const rt::shape& s, std::string name = {}) {
    tensor t = empty(type, s, std::move(name));
    std::fill_n(t.data_, t.bytes(), std::byte{0});
    return t;
  }
  // Returns: a view of `data`, which must outlive every use of the view and
  // be aligned for the dtype.
  static tensor view(dtype type, const rt::shape& s, void* data, std::string name = {},
                     std::shared_ptr<const void> keep_alive = {}) {
    check_rank(s, name);
    tensor t;
    t.type_ = type;
    t.shape_ = s;
    t.data_ = static_cast<std::byte*>(data);
    t.keep_alive_ = std::move(keep_alive);
    t.name_ = std::move(name);
    return t;
  }

  dtype type() const { return type_; }
  const rt::shape& shape() const { return shape_; }
  std::int64_t numel() const { return shape_.numel(); }
  std::size_t bytes() const { return static_cast<std::size_t>(numel()) * dtype_size(type_); }
  const std::string& name() const { return name_; }
  void set_name(std::string n) { name_ = std::move(n); }
  bool owns_storage() const { return owner_ != nullptr; }

  // Returns: the elements as T. Throws std::invalid_argument when T is not
  // the tensor's dtype.
  template <class T>
  std::span<T> values() {
    check<T>();
    return {reinterpret_cast<T*>(data_), static_cast<std::size_t>(numel())};
  }
  template <class T>
  std::span<const T> values() const {
    check<T>();
    return {reinterpret_cast<const T*>(data_), static_cast<std::size_t>(numel())};
  }
  template <class T>
  T* data() {
    return values<T>().data();
  }
  template <class T>
  const T* data() const {
    return values<T>().data();
  }
  void* raw() { return data_; }
  const void* raw() const { return data_; }

  // Returns: a view of the same data with another shape of equal size.
  tensor reshaped(const rt::shape& s) const {
    if (s.numel() != numel())
      throw std::invalid_argument("tensor " + name_ + ": cannot reshape " + shape_.str() + " to " + s.str());
    check_rank(s, name_);
    tensor t = *this;
    t.shape_ = s;
    return t;
  }

 private:
  template <class T>
  void check() const {
    if (dtype_of<std::remove_const_t<T>> != type_)
      throw std::invalid_argument("tensor " + name_ + ": is " + std::string(name_of(type_)) + ", not " +
                                  std::string(name_of(dtype_of<std::remove_const_t<T>>)));
  }

  dtype type_ = dtype::f32;
  rt::shape shape_;
  std::byte* data_ = nullptr;
  std::shared_ptr<std::byte> owner_;
  std::shared_ptr<const void> keep_alive_;
  std::string name_;
};

}  // namespace sphereocc::rt
