// fbpf::Expected — a value or an error, for results that can fail at the edge (docs/design.md §5).
// C++20 has no std::expected; this is the small subset fbpf uses. Thread context: any.
#pragma once

#include <cassert>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace fbpf {

// The error of a failed operation: a human-readable message that names what was wrong
// (the key, the field, the offset). Building one allocates: not for RT paths, which use codes.
struct Error {
  std::string message;
  // The offending field or key, relative to its component ("lambda"), when one is to blame;
  // the configuration loader uses it to point at the file's line.
  std::string field;
};

template <class E>
class Unexpected {
 public:
  explicit Unexpected(E error) : error_(std::move(error)) {}
  [[nodiscard]] const E& error() const& { return error_; }
  [[nodiscard]] E&& error() && { return std::move(error_); }

 private:
  E error_;
};

inline Unexpected<Error> make_error(std::string message, std::string field = {}) {
  return Unexpected<Error>(Error{std::move(message), std::move(field)});
}

template <class T, class E = Error>
class [[nodiscard]] Expected {
 public:
  using value_type = T;
  using error_type = E;

  Expected() requires std::is_default_constructible_v<T> : storage_(std::in_place_index<0>) {}
  Expected(T value) : storage_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit
  template <class G>
  Expected(Unexpected<G> error)  // NOLINT: implicit by design, as std::expected
      : storage_(std::in_place_index<1>, E(std::move(error).error())) {}

  [[nodiscard]] bool has_value() const { return storage_.index() == 0; }
  explicit operator bool() const { return has_value(); }

  [[nodiscard]] T& value() & { return checked_value(); }
  [[nodiscard]] const T& value() const& { return const_cast<Expected*>(this)->checked_value(); }
  [[nodiscard]] T&& value() && { return std::move(checked_value()); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  [[nodiscard]] const E& error() const& {
    assert(!has_value());
    return std::get<1>(storage_);
  }
  [[nodiscard]] E&& error() && {
    assert(!has_value());
    return std::get<1>(std::move(storage_));
  }

 private:
  T& checked_value() {
    assert(has_value() && "Expected::value() on an error");
    return std::get<0>(storage_);
  }
  std::variant<T, E> storage_;
};

// Expected<void>: success or an error.
template <class E>
class [[nodiscard]] Expected<void, E> {
 public:
  Expected() = default;
  template <class G>
  Expected(Unexpected<G> error)  // NOLINT: implicit by design, as std::expected
      : error_(E(std::move(error).error())), ok_(false) {}

  [[nodiscard]] bool has_value() const { return ok_; }
  explicit operator bool() const { return ok_; }
  [[nodiscard]] const E& error() const& {
    assert(!ok_);
    return error_;
  }

 private:
  E error_{};
  bool ok_ = true;
};

}  // namespace fbpf
