// Exact-message checks of exceptions, for every module's tests (Drake's DRAKE_EXPECT_THROWS_MESSAGE):
// a bad input's one-line message is part of the interface, so tests compare it whole.
#pragma once

#include <gtest/gtest.h>

#include <string>

/// Expects `statement` to throw `exception_type` whose what() equals `message` exactly.
#define BINPICK_EXPECT_THROWS_MESSAGE(statement, exception_type, message)                     \
  do {                                                                                        \
    bool binpick_thrown_ = false;                                                             \
    try {                                                                                     \
      statement;                                                                              \
    } catch (const exception_type& binpick_e_) {                                              \
      binpick_thrown_ = true;                                                                 \
      EXPECT_EQ(std::string(binpick_e_.what()), std::string(message)) << "from: " #statement; \
    }                                                                                         \
    EXPECT_TRUE(binpick_thrown_) << #statement " threw no " #exception_type;                  \
  } while (false)
