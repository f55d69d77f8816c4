// States as bytes (internal): what one process of a distributed run sends another. Numbers are
// copied bit for bit, in the byte order of the machine (every rank of a run is the same build).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace critter::detail {

using Bytes = std::vector<std::byte>;

// Appends values to a byte buffer.
class Packer {
 public:
  explicit Packer(Bytes& out) : out_(out) {}
  template <class T>
  requires std::is_trivially_copyable_v<T>
  void put(const T& value) {
    const std::size_t at = out_.size();
    out_.resize(at + sizeof(T));
    std::memcpy(out_.data() + at, &value, sizeof(T));
  }
  template <class T>
  requires std::is_trivially_copyable_v<T>
  void put(const std::vector<T>& values) {
    put(static_cast<std::uint64_t>(values.size()));
    const auto* p = reinterpret_cast<const std::byte*>(values.data());
    out_.insert(out_.end(), p, p + values.size() * sizeof(T));
  }
  void put(const Bytes& bytes) {
    put(static_cast<std::uint64_t>(bytes.size()));
    out_.insert(out_.end(), bytes.begin(), bytes.end());
  }
  // What fill(out) appends, framed as put(Bytes) frames bytes, written in place: a large state
  // is not packed into a buffer of its own and copied (each fresh buffer of a state of tens of
  // MB costs its pages' first-touch faults).
  template <class Fill>
  void put_nested(Fill&& fill) {
    const std::size_t at = out_.size();
    put(std::uint64_t{0});
    fill(out_);
    const auto length = static_cast<std::uint64_t>(out_.size() - at - sizeof(std::uint64_t));
    std::memcpy(out_.data() + at, &length, sizeof(length));
  }

 private:
  Bytes& out_;
};

// Reads back what a Packer wrote, in the same order; throws std::runtime_error past the end.
class Unpacker {
 public:
  explicit Unpacker(std::span<const std::byte> in) : in_(in) {}
  template <class T>
  requires std::is_trivially_copyable_v<T>
  void get(T& value) { take(&value, sizeof(T)); }
  template <class T>
  requires std::is_trivially_copyable_v<T>
  void get(std::vector<T>& values) {
    std::uint64_t n = 0;
    get(n);
    if (n > in_.size() / std::max<std::size_t>(1, sizeof(T))) fail();
    values.resize(n);
    take(values.data(), n * sizeof(T));
  }
  void get(Bytes& bytes) {
    const auto view = get_view();
    bytes.assign(view.begin(), view.end());
  }
  // What put(Bytes) or put_nested wrote, as a view into the input (no copy).
  std::span<const std::byte> get_view() {
    std::uint64_t n = 0;
    get(n);
    if (n > in_.size()) fail();
    const auto view = in_.first(n);
    in_ = in_.subspan(n);
    return view;
  }
  template <class T>
  T get() {
    T value{};
    get(value);
    return value;
  }
  bool done() const { return in_.empty(); }

 private:
  [[noreturn]] static void fail() { throw std::runtime_error("a packed state ends too soon"); }
  void take(void* out, std::size_t n) {
    if (n > in_.size()) fail();
    if (n > 0) std::memcpy(out, in_.data(), n);
    in_ = in_.subspan(n);
  }
  std::span<const std::byte> in_;
};

}  // namespace critter::detail
