// Named weights from a safetensors file, as runtime tensors.
//
// A weight_store maps the file once (io/safetensors.hpp: zero-copy where the
// data is aligned) and hands out f32 views by name, each checked against the
// shape its consumer expects. It remembers which names were taken, so a
// loader can reject a file with weights it did not use (a checkpoint of
// another configuration) as firmly as one that lacks weights.
#pragma once

#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/io/safetensors.hpp"
#include "sphereocc/runtime/tensor.hpp"

namespace sphereocc::rt {

class weights_error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class weight_store {
 public:
  // Throws io::io_error for a file that is not valid safetensors.
  explicit weight_store(const std::filesystem::path& path)
      : file_(std::make_shared<io::safetensors_file>(io::read_safetensors(path))) {}
  explicit weight_store(io::safetensors_file file) : file_(std::make_shared<io::safetensors_file>(std::move(file))) {}

  const std::string& file_name() const { return file_->name(); }
  const io::safetensors_file& file() const { return *file_; }
  const std::map<std::string, std::string>& metadata() const { return file_->metadata(); }
  bool has(const std::string& name) const { return file_->find(name) != nullptr; }
  // Drops the file's resident pages (io::safetensors_file::release_resident);
  // every view stays valid.
  void release_resident() const noexcept { file_->release_resident(); }

  // Returns: a view of tensor `name` (F32) with shape `expected`; the view
  // keeps the file mapped.
  // Throws weights_error naming the file and the tensor when it is missing,
  // not F32, or of another shape.
  tensor get(const std::string& name, const shape& expected) {
    const io::tensor_view* t = file_->find(name);
    if (!t) throw weights_error(file_->name() + ": missing weight '" + name + "' " + expected.str());
    if (t->dtype != dtype::f32)
      throw weights_error(file_->name() + ": weight '" + name + "' is " + std::string(io::safetensors_name(t->dtype)) +
                          ", needs F32");
    if (t->shape != expected)
      throw weights_error(file_->name() + ": weight '" + name + "' is " + t->shape.str() + ", needs " + expected.str());
    used_.insert(name);
    // Constants are never written by the runtime; the view is read-only in use.
    return tensor::view(dtype::f32, expected, const_cast<std::byte*>(t->data.data()), name, file_);
  }

  // Returns: the names in the file that no get() asked for, sorted.
  std::vector<std::string> unused() const {
    std::vector<std::string> out;
    for (const auto& t : file_->tensors())
      if (!used_.count(t.name)) out.push_back(t.name);
    std::sort(out.begin(), out.end());
    return out;
  }

  // Throws weights_error listing (up to 10 of) the unused weights, if any.
  void check_all_used() const {
    const auto rest = unused();
    if (rest.empty()) return;
    std::string list;
    for (std::size_t i = 0; i < rest.size() && i < 10; ++i) list += (i ? ", " : "") + rest[i];
    throw weights_error(file_->name() + ": " + std::to_string(rest.size()) + " unexpected weight" +
                        (rest.size() == 1 ? "" : "s") + ": " + list + (rest.size() > 10 ? ", ..." : ""));
  }

 private:
  std::shared_ptr<io::safetensors_file> file_;
  std::set<std::string> used_;
};

}  // namespace sphereocc::rt
