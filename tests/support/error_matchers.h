#pragma once
/// \file
/// Assertions on lidarpr::Error, shared by every test binary:
///   EXPECT_THAT(message_of([&] { read(path); }), HasSubstr("names the file"));
///   EXPECT_THAT([&] { read(path); }, ThrowsError(HasSubstr("names the file")));

#include <gmock/gmock.h>

#include <functional>
#include <string>

#include "core/error.h"

namespace lidarpr::testing {

/// The message of the lidarpr::Error that `body` throws, or "(no error)" when it throws
/// none (another exception type propagates and fails the test).
inline std::string message_of(const std::function<void()>& body) {
  try {
    body();
  } catch (const Error& error) {
    return error.what();
  }
  return "(no error)";
}

/// Matches a callable that throws lidarpr::Error whose message matches `message`.
template <typename Matcher>
auto ThrowsError(Matcher message) {
  return ::testing::ThrowsMessage<Error>(message);
}

}  // namespace lidarpr::testing
