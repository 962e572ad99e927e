// Assertions on error messages shared by the tests.
#pragma once

#include <gtest/gtest.h>

#include <string>

// Expects `needle` inside `haystack` (a message), printing the message when it is not.
#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)
