// Errors as values: a Result<T> holds either a T or a one-line error message.
//
// Below main() nothing throws across a module boundary; a function that can fail returns
// Status (Result<void>) or Result<T>, and main() turns the message into a log line and an
// exit code. The message names the thing and the reason, e.g.
// "camera file:clip.y4m: cannot open: No such file or directory".
#pragma once

#include <string>
#include <system_error>
#include <utility>
#include <variant>

namespace am {

struct Error {
    std::string message;
};

template <class T>
class [[nodiscard]] Result {
public:
    Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design
    Result(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design

    bool ok() const { return v_.index() == 0; }
    explicit operator bool() const { return ok(); }

    T& value() & { return std::get<0>(v_); }
    const T& value() const& { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }

    // The message; empty when ok().
    const std::string& error() const {
        static const std::string none;
        return ok() ? none : std::get<1>(v_).message;
    }

private:
    std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
public:
    Result() = default;
    Result(Error error) : error_(std::move(error.message)), failed_(true) {}  // NOLINT

    bool ok() const { return !failed_; }
    explicit operator bool() const { return ok(); }
    const std::string& error() const { return error_; }

private:
    std::string error_;
    bool failed_ = false;
};

using Status = Result<void>;

inline Error fail(std::string message) {
    return Error{std::move(message)};
}

// The reason for an errno value, for the end of a message: errnoText(ENOENT) is
// "No such file or directory". Thread-safe, unlike strerror().
inline std::string errnoText(int error) {
    return std::generic_category().message(error);
}

}  // namespace am
