// Result<T>: a value or a start-up error message (std::expected is C++23; we build C++20).
// Errors name what failed and how to fix it; the hot path never produces one.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace teleop::ipc {

template <class T>
class Result {
public:
    static Result ok(T value) { return Result(std::move(value), {}); }
    static Result fail(std::string message) { return Result(std::nullopt, std::move(message)); }

    explicit operator bool() const noexcept { return value_.has_value(); }
    T& value() & { return *value_; }
    T&& value() && { return std::move(*value_); }
    const std::string& error() const noexcept { return error_; }

private:
    Result(std::optional<T> v, std::string e) : value_(std::move(v)), error_(std::move(e)) {}
    std::optional<T> value_;
    std::string error_;
};

}  // namespace teleop::ipc
