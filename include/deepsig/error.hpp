// deepsig: the exception hierarchy.
//
// Everything deepsig throws because of bad input derives from `deepsig::error`:
//   - parse_error    text files (ASF, AMC, BVH, label tables): carries file, line, column,
//                    and formats `what()` as `file:line:col: error: message`, the form
//                    compilers use, so editors and terminals can jump to the spot;
//   - format_error   binary files we write (models, indexes): wrong magic, version, shape,
//                    checksum, truncation; `what()` is `file: error: message`;
//   - skeleton_error a skeleton that cannot be used (missing bone for a layout, invalid
//                    hierarchy, DOF mismatch);
//   - training_error learning that diverged (NaN or exploding weights) or was misconfigured;
//   - shape_error    data of the wrong shape handed to a public function (a view with the wrong
//                    number of rows or columns, a span of the wrong length, a channel index
//                    out of range).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Base of every exception deepsig throws for bad input or failed work.
class error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A malformed text file. Lines and columns are 1-based; column counts bytes.
class parse_error : public error {
 public:
  parse_error(std::string file, std::size_t line, std::size_t column, std::string message)
      : error(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
              ": error: " + message),
        file_(std::move(file)),
        line_(line),
        column_(column),
        message_(std::move(message)) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  [[nodiscard]] std::size_t column() const noexcept { return column_; }
  /// The message without the position prefix.
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
  std::string message_;
};

/// A binary file that is truncated, corrupted, foreign, or of another configuration.
class format_error : public error {
 public:
  format_error(std::string file, std::string message)
      : error(file + ": error: " + message), file_(std::move(file)), message_(std::move(message)) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  std::string message_;
};

/// A skeleton that cannot serve the requested purpose (for example it lacks a bone that a
/// compile-time layout needs). The message names what is missing.
class skeleton_error : public error {
 public:
  using error::error;
};

/// Training that diverged or was asked for something impossible.
class training_error : public error {
 public:
  using error::error;
};

/// Data of the wrong shape handed to a public function of learn/, features/ or index/: a view
/// with the wrong rows or columns for the model, a span of the wrong length, a channel index out
/// of range. Checked and thrown in every build, with or without DEEPSIG_ASSERT (which guards
/// only internal invariants), before anything is read or written; the message names the
/// function, what it expected and what it got. (Training data of the wrong shape is reported as
/// training_error, which train() documents.)
class shape_error : public error {
 public:
  using error::error;
};

/// A file that could not be opened, read or written (the OS reason is in the message).
class io_error : public error {
 public:
  using error::error;
};

DEEPSIG_END_NAMESPACE
