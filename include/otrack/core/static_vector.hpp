#pragma once
// A vector with its capacity fixed at compile time: no heap, ever.

#include <array>
#include <cstddef>
#include <span>
#include <type_traits>

namespace otrack {

template <class T, std::size_t N>
class StaticVector {
  static_assert(std::is_trivially_destructible_v<T>,
                "otrack::StaticVector holds trivially destructible values only");

 public:
  using value_type = T;
  using iterator = T*;
  using const_iterator = const T*;

  static constexpr std::size_t capacity() { return N; }
  [[nodiscard]] constexpr std::size_t size() const { return size_; }
  [[nodiscard]] constexpr bool empty() const { return size_ == 0; }
  [[nodiscard]] constexpr bool full() const { return size_ == N; }

  // Returns false (and drops the value) when full: the caller decides what overflow means.
  constexpr bool push_back(const T& value) {
    if (size_ == N) return false;
    data_[size_++] = value;
    return true;
  }
  constexpr void pop_back() { --size_; }
  constexpr void clear() { size_ = 0; }
  constexpr void resize(std::size_t n) { size_ = n < N ? n : N; }

  constexpr T& operator[](std::size_t i) { return data_[i]; }
  constexpr const T& operator[](std::size_t i) const { return data_[i]; }
  constexpr T& back() { return data_[size_ - 1]; }
  constexpr const T& back() const { return data_[size_ - 1]; }
  constexpr T* begin() { return data_.data(); }
  constexpr T* end() { return data_.data() + size_; }
  constexpr const T* begin() const { return data_.data(); }
  constexpr const T* end() const { return data_.data() + size_; }
  constexpr std::span<const T> span() const { return {data_.data(), size_}; }

 private:
  std::array<T, N> data_{};
  std::size_t size_ = 0;
};

}  // namespace otrack
